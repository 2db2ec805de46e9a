# plant and demo: plant.yaml keys and the demo's options. `p.yaml` is a plant on a
# three-turbine row with one key changed.
- name: plant step zero
  files: &plant
    row.yaml: "turbine: {root}/config/turbines/v80.yaml\nturbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n  - {id: C, x: 1120, y: 0}\n"
    p.yaml: "layout: row.yaml\noutages: []\nstep: 0\n"
  args: [plant, --config, p.yaml]
  refuse: ['step']
- name: plant publish period not a whole number of steps
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\nstep: 0.3\npublish_period: 1.0\n"}
  args: [plant, --config, p.yaml]
  refuse: ['publish_period']
- name: plant wind TI of 2
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\nwind: {kind: generator, ti: 2.0}\n"}
  args: [plant, --config, p.yaml]
  refuse: ['ti', '2']
- name: plant wind direction 1e20
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\nwind: {kind: generator, direction: 1.0e20}\n"}
  args: [plant, --config, p.yaml]
  refuse: ['direction', '[0, 360)']
- name: plant wind speed 1e6
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\nwind: {kind: generator, speed: 1.0e6}\n"}
  args: [plant, --config, p.yaml]
  refuse: ['speed', '(0, 70]']
- name: plant truth with a NaN yaw loss exponent
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\ntruth: {yaw_loss_exponent: .nan}\n"}
  args: [plant, --config, p.yaml]
  refuse: ['truth: yaw_loss_exponent', 'NaN']
- name: plant truth with wakes that never grow
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\ntruth: {expansion_scale: 0}\n"}
  args: [plant, --config, p.yaml]
  refuse: ['truth: expansion_scale', '[0.1, 10]']
- name: plant truth scaling an unknown turbine's power
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\ntruth: {power_scale: {Z: 0.9}}\n"}
  args: [plant, --config, p.yaml]
  refuse: ['truth.power_scale.Z', 'unknown turbine id']
- name: plant truth with a negative power factor
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\ntruth: {power_scale: {A: -1}}\n"}
  args: [plant, --config, p.yaml]
  refuse: ['truth: power_scale.A', '-1']
- name: plant truth with an added turbulence it lacks
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\ntruth: {turbulence: jensen}\n"}
  args: [plant, --config, p.yaml]
  refuse: ['jensen', 'crespo_hernandez']
- name: plant truth with added turbulence on a variant of fixed k
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\nvariant: bastankhah\ntruth: {turbulence: crespo_hernandez}\n"}
  args: [plant, --config, p.yaml]
  refuse: ['truth: turbulence', 'niayifar']
- name: plant outage of an unknown turbine
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: [{turbine: NOPE, start: 0, end: 10}]\n"}
  args: [plant, --config, p.yaml]
  refuse: ['NOPE']
- name: plant outage that ends before it starts
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: [{turbine: A, start: 10, end: 0}]\n"}
  args: [plant, --config, p.yaml]
  refuse: ['outages[0]']
- name: plant negative yaw rate
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\nyaw_rate: -1\n"}
  args: [plant, --config, p.yaml]
  refuse: ['yaw_rate', '-1']
- name: plant negative noise
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\nnoise: {speed_std: -1}\n"}
  args: [plant, --config, p.yaml]
  refuse: ['noise']
- name: plant of a million years
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\nduration: 3.2e13\n"}
  args: [plant, --config, p.yaml]
  refuse: ['duration', '32000000000000']
- name: plant unknown key
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\nturbulence: 5\n"}
  args: [plant, --config, p.yaml]
  refuse: ['p.yaml', 'turbulence']
- name: plant wind file missing
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\nwind: {kind: csv, path: none.csv}\n"}
  args: [plant, --config, p.yaml]
  refuse: ['none.csv']
- name: demo of zero minutes
  args: [demo, --config, '{root}/config/controller.yaml', --plant-config, '{root}/config/plant.yaml', --minutes, 0, --output, rec]
  refuse: ['minutes', '0']
- name: demo of NaN minutes
  args: [demo, --config, '{root}/config/controller.yaml', --plant-config, '{root}/config/plant.yaml', --minutes, nan, --output, rec]
  refuse: ['minutes', 'NaN']
- name: demo of a trillion minutes
  args: [demo, --config, '{root}/config/controller.yaml', --plant-config, '{root}/config/plant.yaml', --minutes, 1e12, --output, rec]
  refuse: ['minutes', '1000000000000']
- name: demo at speed zero
  args: [demo, --config, '{root}/config/controller.yaml', --plant-config, '{root}/config/plant.yaml', --speed, 0, --output, rec]
  refuse: ['speed', '0']
- name: demo at negative speed
  args: [demo, --config, '{root}/config/controller.yaml', --plant-config, '{root}/config/plant.yaml', --speed, -60, --output, rec]
  refuse: ['speed', '-60']
- name: demo plot into a missing directory
  args: [demo, --config, '{root}/config/controller.yaml', --plant-config, '{root}/config/plant.yaml', --minutes, 1, --output, rec, --plot, no/such/p.png]
  refuse: ['no/such/p.png']
- name: demo JSON into a missing directory
  args: [demo, --config, '{root}/config/controller.yaml', --plant-config, '{root}/config/plant.yaml', --minutes, 1, --output, rec, --json, no/such/s.json]
  refuse: ['no/such/s.json']
- name: demo with a bad controller configuration
  files: {c.yaml: "layout: {root}/config/layouts/hornsrev1.yaml\ncontrol: {yaw_max: 120}\n"}
  args: [demo, --config, c.yaml, --plant-config, '{root}/config/plant.yaml', --output, rec]
  refuse: ['yaw_max', '120']
- name: plant negative deadband
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\ndeadband: -1\n"}
  args: [plant, --config, p.yaml]
  refuse: ['deadband']
- name: plant NaN controller wait
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\nwait_for_controller: .nan\n"}
  args: [plant, --config, p.yaml]
  refuse: ['wait_for_controller']
- name: plant sim speed zero
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\nspeed: 0\n"}
  args: [plant, --config, p.yaml]
  refuse: ['speed', '0']
- name: plant step of a microsecond
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\nstep: 1.0e-6\npublish_period: 1.0\n"}
  args: [plant, --config, p.yaml]
  refuse: ['step', '0.000001']
- name: plant bad topic
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\ntopics: {wind_condition: wind condition}\n"}
  args: [plant, --config, p.yaml]
  refuse: ['topics.wind_condition', 'must start with /']
- name: plant missing layout
  files: {<<: *plant, p.yaml: "layout: none.yaml\noutages: []\n"}
  args: [plant, --config, p.yaml]
  refuse: ['none.yaml']
- name: plant wind series with a NaN time
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\nwind: {kind: csv, path: w.csv}\n", w.csv: "t,speed,direction,ti\nnan,8,270,0.06\n"}
  args: [plant, --config, p.yaml]
  refuse: ['w.csv', 'line 2']
- name: plant generator with a negative time constant
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\nwind: {kind: generator, time_constant: -60}\n"}
  args: [plant, --config, p.yaml]
  refuse: ['time_constant']
- name: demo with a bad plant configuration
  files: {p.yaml: "layout: {root}/config/layouts/hornsrev1.yaml\noutages: []\nyaw_rate: 0\n"}
  args: [demo, --config, '{root}/config/controller.yaml', --plant-config, p.yaml, --output, rec]
  refuse: ['yaw_rate', '0']
- name: plant lockstep period not a whole number of publish periods
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\nlockstep: {control_period: 2.5}\n"}
  args: [plant, --config, p.yaml]
  refuse: ['lockstep.control_period', 'whole number']
- name: plant lockstep timeout zero
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\nlockstep: {timeout: 0}\n"}
  args: [plant, --config, p.yaml]
  refuse: ['lockstep.timeout', '0']
- name: plant negative direction fluctuation
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\nwind: {kind: generator, direction_std: -2}\n"}
  args: [plant, --config, p.yaml]
  refuse: ['wind', 'stds']
- name: demo seeds running backwards
  args: [demo, --seeds, '8..1', --output, rec]
  refuse: ['seeds', 'backwards']
- name: demo seeds that are not numbers
  args: [demo, --seeds, 'one,two', --output, rec]
  refuse: ['seeds', 'one']
- name: demo of a million seeds
  args: [demo, --seeds, '1..1000000', --output, rec]
  refuse: ['seeds', '1000']
- name: demo seeds with a negative direction std
  args: [demo, --config, '{root}/config/controller.yaml', --plant-config, '{root}/config/plant.yaml', --seeds, '1..2', --direction-std, -4, --output, rec]
  refuse: ['wind', 'stds']
- name: demo seeds over a wind series
  files: {<<: *plant, w.csv: "t,speed,direction,ti\n0,8,270,0.06\n", p.yaml: "layout: {root}/config/layouts/hornsrev1.yaml\noutages: []\nwind: {kind: csv, path: w.csv}\n"}
  args: [demo, --config, '{root}/config/controller.yaml', --plant-config, p.yaml, --seeds, '1..2', --minutes, 1, --output, rec]
  refuse: ['seeds', 'generator']
- name: simulate of zero minutes
  args: [simulate, --config, '{root}/config/controller.yaml', --plant-config, '{root}/config/plant.yaml', --minutes, 0]
  refuse: ['minutes', '0']
- name: simulate a plant of other turbines
  files: {<<: *plant, p.yaml: "layout: row.yaml\noutages: []\n"}
  args: [simulate, --config, '{root}/config/controller.yaml', --plant-config, p.yaml, --minutes, 1]
  refuse: ['layout', 'different turbines']
- name: simulate with a seed that is not a number
  args: [simulate, --seed, '-1']
  refuse: ['seed', '-1']
- name: simulate JSON into a missing directory
  args: [simulate, --config, '{root}/config/controller.yaml', --plant-config, '{root}/config/plant.yaml', --minutes, 1, --json, no/such/s.json]
  refuse: ['no/such/s.json']
