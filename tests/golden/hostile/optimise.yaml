# optimise: one wind condition and the optimiser's settings. `row.yaml` is three V80s in a row.
- name: yaw bounds of 200 degrees
  files: &row {row.yaml: "turbine: {root}/config/turbines/v80.yaml\nturbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n  - {id: C, x: 1120, y: 0}\n"}
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --yaw-min, -200, --yaw-max, 200]
  refuse: ['yaw_min', '-200', '(-90, 90)']
- name: yaw bounds reversed
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --yaw-min, 10, --yaw-max, -10]
  refuse: ['yaw_min', 'yaw_max']
- name: yaw bound NaN
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --yaw-max, nan]
  refuse: ['yaw_max', 'NaN']
- name: ws 1 m/s has nothing to gain
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 1, --wd, 270, --ti, 0.06, --optimiser, serial-refine, --json]
  answer: '"gain":0.0'
- name: negative ws as its own argument
  files: *row
  args: [optimise, --layout, row.yaml, --ws, -8, --wd, 270, --ti, 0.06]
  refuse: ['ws', '-8']
- name: ws 1e6
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 1e6, --wd, 270, --ti, 0.06]
  refuse: ['ws', '(0, 70]']
- name: ws infinite
  files: *row
  args: [optimise, --layout, row.yaml, --ws, inf, --wd, 270, --ti, 0.06]
  refuse: ['ws', 'inf']
- name: wd 1e20
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 1e20, --ti, 0.06]
  refuse: ['wd', '[0, 360)']
- name: wd -90
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, -90, --ti, 0.06]
  refuse: ['wd', '[0, 360)']
- name: wd 400
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 400, --ti, 0.06]
  refuse: ['wd', '[0, 360)']
- name: wd 360
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 360, --ti, 0.06]
  refuse: ['wd', '[0, 360)']
- name: ti 1.5
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 1.5]
  refuse: ['ti', '(0, 1)']
- name: ti NaN
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, nan]
  refuse: ['ti', 'NaN']
- name: a hundred million points per pass
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --optimiser, serial-refine, --passes, 100000000, --budget-evaluations, 100]
  refuse: ['passes[0]', '100000000']
- name: zero points per pass
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --optimiser, serial-refine, --passes, 0]
  refuse: ['passes[0]']
- name: an odd refinement pass
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --optimiser, serial-refine, --passes, '5,3']
  refuse: ['passes[1]', 'even']
- name: ten thousand passes
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --optimiser, serial-refine, --passes, "4,4,4,4,4,4,4,4,4,4,4,4,4,4,4,4,4,4,4,4,4,4,4,4,4,4,4,4,4,4,4,4,4,4,4,4,4,4"]
  refuse: ['passes', 'at most']
- name: GA population zero
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --population, 0]
  refuse: ['population']
- name: GA population of a hundred million
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --population, 100000000]
  refuse: ['population', '100000000']
- name: GA generations of a hundred million
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --generations, 100000000]
  refuse: ['generations', '100000000']
- name: crossover probability 2
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --crossover, 2]
  refuse: ['crossover', '[0, 1]']
- name: mutation probability -1
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --mutation, -1]
  refuse: ['mutation', '[0, 1]']
- name: negative time budget
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --budget-seconds, -1]
  refuse: ['budget_seconds', '-1']
- name: NaN time budget
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --budget-seconds, nan]
  refuse: ['budget_seconds', 'NaN']
- name: zero evaluation budget
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --budget-evaluations, 0]
  refuse: ['budget_evaluations', '0']
- name: an unknown unavailable turbine
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --unavailable, NOPE]
  refuse: ['unavailable', 'NOPE']
- name: no such layout
  args: [optimise, --layout, missing.yaml, --ws, 8, --wd, 270, --ti, 0.06]
  refuse: ['missing.yaml', 'No such file']
- name: layout with duplicate ids
  files: {row.yaml: "turbine: {root}/config/turbines/v80.yaml\nturbines:\n  - {id: A, x: 0, y: 0}\n  - {id: A, x: 560, y: 0}\n"}
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06]
  refuse: ['"A"']
- name: layout with two turbines on one spot
  files: {row.yaml: "turbine: {root}/config/turbines/v80.yaml\nturbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 0, y: 0}\n"}
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06]
  refuse: ['position']
- name: layout with a NaN coordinate
  files: {row.yaml: "turbine: {root}/config/turbines/v80.yaml\nturbines:\n  - {id: A, x: .nan, y: 0}\n  - {id: B, x: 560, y: 0}\n"}
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06]
  refuse: ['x', 'finite']
- name: layout with no turbines
  files: {row.yaml: "turbine: {root}/config/turbines/v80.yaml\nturbines: []\n"}
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06]
  refuse: ['turbines']
- name: layout YAML syntax error
  files: {row.yaml: "turbines:\n  - {id: A, x: 0, y: 0\n  - {id: B\n"}
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06]
  refuse: ['row.yaml', 'line']
- name: plot into a missing directory
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --optimiser, geometric, --plot, no/such/p.png]
  refuse: ['no/such/p.png']
- name: surrogate with NaN weights
  files: *row
  copy: [model]
  damage: nan_weights
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --backend, surrogate, --model, model]
  refuse: ['not finite']
- name: the largest GA, bounded by its evaluation budget
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --population, 10000, --generations, 100000, --budget-evaluations, 20000, --json]
  answer: '"evaluations":20001'
- name: the largest GA on Horns Rev 1, bounded by a one-second budget
  args: [optimise, --layout, '{root}/config/layouts/hornsrev1.yaml', --ws, 8, --wd, 270, --ti, 0.06, --population, 10000, --generations, 100000, --budget-seconds, 1, --json]
  answer: '"gain":'
- name: the most Serial-Refine passes of the most points
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --optimiser, serial-refine, --budget-evaluations, 20000, --json, --passes, "999,1000,1000,1000,1000,1000,1000,1000,1000,1000,1000,1000,1000,1000,1000,1000,1000,1000,1000,1000,1000,1000,1000,1000,1000,1000,1000,1000,1000,1000,1000,1000"]
  answer: '"gain":'
- name: every turbine unavailable
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --unavailable, 'A,B,C']
  refuse: ['no turbine is available']
- name: an infinite time budget
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --budget-seconds, inf]
  refuse: ['budget_seconds', 'inf']
- name: an evaluation budget beyond the maximum
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --budget-evaluations, 1000000000000]
  refuse: ['budget_evaluations', '1000000000000']
- name: an unknown rotor average
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --rotor-average, gq9x9]
  refuse: ["invalid value 'gq9x9'"]
- name: ti 1
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 1]
  refuse: ['ti', '(0, 1)']
- name: wd NaN
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, nan, --ti, 0.06]
  refuse: ['wd', 'NaN']
- name: a CSV layout with a word for a coordinate
  files: {row.csv: "id,x,y\nA,0,0\nB,east,0\n"}
  args: [optimise, --layout, row.csv, --ws, 8, --wd, 270, --ti, 0.06]
  refuse: ['row.csv']
- name: a layout naming a missing turbine file
  files: {row.yaml: "turbine: none.yaml\nturbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n"}
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06]
  refuse: ['none.yaml']
- name: a single-turbine farm has nothing to steer
  files: {row.yaml: "turbine: {root}/config/turbines/v80.yaml\nturbines:\n  - {id: A, x: 0, y: 0}\n"}
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --optimiser, serial-refine, --json]
  answer: '"gain":0.0'
- name: the residual surrogate standing in for another wake model
  args: [optimise, --layout, '{root}/config/layouts/hornsrev1.yaml', --ws, 8, --wd, 270, --ti, 0.06, --backend, surrogate, --model, '{root}/models/wakesteer-residual', --rotor-average, centre, --generations, 2]
  refuse: ['residual model', 'niayifar with gq4x4', 'centre']
- name: direction std negative
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --wd-std, -3]
  refuse: ['wd_std', '-3']
- name: direction std NaN
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --wd-std, nan]
  refuse: ['wd_std', 'NaN']
- name: direction std of a billion degrees
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --wd-std, 1e9]
  refuse: ['wd_std', '1000000000']
- name: direction spacing zero
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --wd-std, 3, --wd-spacing, 0]
  refuse: ['spacing', '0']
- name: direction std of 30 degrees on the finest spacing
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --wd-std, 30, --wd-spacing, 0.1, --optimiser, anytime, --budget-evaluations, 5000]
  answer: 'gain'
- name: added turbulence on the surrogate
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --backend, surrogate, --turbulence, crespo-hernandez]
  refuse: ['objective.turbulence', 'surrogate']
- name: added turbulence on bastankhah
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --variant, bastankhah, --turbulence, crespo-hernandez]
  refuse: ['turbulence', 'niayifar']
- name: a deficit cutoff of zero
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --optimiser, anytime, --deficit-cutoff, 0]
  refuse: ['deficit_cutoff', '(0, 0.1]']
- name: a NaN deficit cutoff
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --optimiser, anytime, --deficit-cutoff, nan]
  refuse: ['deficit_cutoff', 'NaN']
- name: a deficit cutoff for the surrogate
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --backend, surrogate, --deficit-cutoff, 0.003]
  refuse: ['deficit_cutoff', 'wake_model']
- name: a deficit cutoff within its range
  files: *row
  args: [optimise, --layout, row.yaml, --ws, 8, --wd, 270, --ti, 0.06, --optimiser, anytime, --deficit-cutoff, 0.003]
  answer: 'gain'
