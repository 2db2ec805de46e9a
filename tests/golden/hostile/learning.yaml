# Learning from operation: datasets from recordings and SCADA tables, calibrate, predict, the
# objective's tuning, simulate's campaign and objective options, train --prior. `s.csv` is a
# SCADA table of a three-turbine row (row.yaml), one normal 10-minute window.
- name: from-recordings of a file that is not MCAP
  files: {r.mcap: "not a recording\n"}
  args: [dataset, from-recordings, r.mcap, -o, out]
  refuse: ['r.mcap', 'not an MCAP file']
- name: from-recordings with a zero averaging window
  args: [dataset, from-recordings, '{fixture:operation}.rec/simulate_000.mcap', --average-seconds, '0', -o, out]
  refuse: ['average_seconds', '[1, 86400]']
- name: from-recordings with a NaN averaging window
  args: [dataset, from-recordings, '{fixture:operation}.rec/simulate_000.mcap', --average-seconds, 'nan', -o, out]
  refuse: ['average_seconds', 'NaN']
- name: from-recordings with blocks shorter than a window
  args: [dataset, from-recordings, '{fixture:operation}.rec/simulate_000.mcap', --average-seconds, '120', --block-minutes, '1', -o, out]
  refuse: ['block_seconds', '60 s is shorter than one averaging window, 120 s']
- name: from-recordings with a negative yaw rate
  args: [dataset, from-recordings, '{fixture:operation}.rec/simulate_000.mcap', --yaw-rate, '-1', -o, out]
  refuse: ['yaw_rate', '-1']
- name: from-recordings of a dry run with no window whole
  args: [dataset, from-recordings, '{fixture:recording}/dry_run_000.mcap', -o, out]
  refuse: ['none of the', 'windows was kept']
- name: from-recordings of the same file twice
  args: [dataset, from-recordings, '{fixture:operation}.rec/simulate_000.mcap', '{fixture:operation}.rec/simulate_000.mcap', --block-minutes, '1', -o, out]
  refuse: ['simulate_000.mcap is given more than once']
- name: from-recordings into a folder that holds something
  files: {out/keep.txt: "mine\n"}
  args: [dataset, from-recordings, '{fixture:operation}.rec/simulate_000.mcap', -o, out]
  refuse: ['out', 'not empty']
- name: from-scada of one window
  files: &scada
    row.yaml: "turbine: {root}/config/turbines/v80.yaml\nturbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n  - {id: C, x: 1120, y: 0}\n"
    s.csv: "time,turbine,power_kw,wind_speed,wind_direction,yaw_offset,status\n0,A,1000,8,270,0,0\n0,B,500,6,270,0,0\n0,C,450,6,270,0,0\n"
  args: [dataset, from-scada, s.csv, --layout, row.yaml, --ti, '0.06', -o, out]
  answer: '1 windows of 600 s kept of 1'
- name: from-scada without a status column
  files: {<<: *scada, s.csv: "time,turbine,power_kw,wind_speed,wind_direction,yaw_offset\n0,A,1000,8,270,0\n0,B,500,6,270,0\n0,C,450,6,270,0\n"}
  args: [dataset, from-scada, s.csv, --layout, row.yaml, --ti, '0.06', -o, out]
  refuse: ['s.csv', 'no column "status"']
- name: from-scada with power in MW under power_kw
  files: {<<: *scada, s.csv: "time,turbine,power_kw,wind_speed,wind_direction,yaw_offset,status\n0,A,1.0,8,270,0,0\n0,B,0.5,6,270,0,0\n0,C,0.45,6,270,0,0\n"}
  args: [dataset, from-scada, s.csv, --layout, row.yaml, --ti, '0.06', -o, out]
  refuse: ['power_kw', 'larger unit']
- name: from-scada with power in W under power_kw
  files: {<<: *scada, s.csv: "time,turbine,power_kw,wind_speed,wind_direction,yaw_offset,status\n0,A,1000000,8,270,0,0\n0,B,500000,6,270,0,0\n0,C,450000,6,270,0,0\n"}
  args: [dataset, from-scada, s.csv, --layout, row.yaml, --ti, '0.06', -o, out]
  refuse: ['power_kw', 'smaller unit']
- name: from-scada with a power column of no unit
  files: {<<: *scada, s.csv: "time,turbine,power,wind_speed,wind_direction,yaw_offset,status\n0,A,1000,8,270,0,0\n"}
  args: [dataset, from-scada, s.csv, --layout, row.yaml, --ti, '0.06', -o, out]
  refuse: ['"power" names no unit']
- name: from-scada with an unknown turbine
  files: {<<: *scada, s.csv: "time,turbine,power_kw,wind_speed,wind_direction,yaw_offset,status\n0,A,1000,8,270,0,0\n0,WT99,500,6,270,0,0\n"}
  args: [dataset, from-scada, s.csv, --layout, row.yaml, --ti, '0.06', -o, out]
  refuse: ['line 3', '"WT99" is not a turbine of the layout']
- name: from-scada without ti
  files: *scada
  args: [dataset, from-scada, s.csv, --layout, row.yaml, -o, out]
  refuse: ['no column "ti"', '--ti']
- name: from-scada with a TI of 2
  files: *scada
  args: [dataset, from-scada, s.csv, --layout, row.yaml, --ti, '2', -o, out]
  refuse: ['ti', '(0, 1)']
- name: from-scada with an unreadable time
  files: {<<: *scada, s.csv: "time,turbine,power_kw,wind_speed,wind_direction,yaw_offset,status\nyesterday,A,1000,8,270,0,0\n"}
  args: [dataset, from-scada, s.csv, --layout, row.yaml, --ti, '0.06', -o, out]
  refuse: ['line 2', 'column time', 'yesterday']
- name: from-scada with a time of 1e300 seconds
  files: {<<: *scada, s.csv: "time,turbine,power_kw,wind_speed,wind_direction,yaw_offset,status\n1e300,A,1000,8,270,0,0\n"}
  args: [dataset, from-scada, s.csv, --layout, row.yaml, --ti, '0.06', -o, out]
  refuse: ['line 2', 'column time']
- name: from-scada with a power that is not a number
  files: {<<: *scada, s.csv: "time,turbine,power_kw,wind_speed,wind_direction,yaw_offset,status\n0,A,lots,8,270,0,0\n"}
  args: [dataset, from-scada, s.csv, --layout, row.yaml, --ti, '0.06', -o, out]
  refuse: ['line 2', 'column power_kw', '"lots" is not a number']
- name: from-scada with a status of 9
  files: {<<: *scada, s.csv: "time,turbine,power_kw,wind_speed,wind_direction,yaw_offset,status\n0,A,1000,8,270,0,9\n"}
  args: [dataset, from-scada, s.csv, --layout, row.yaml, --ti, '0.06', -o, out]
  refuse: ['line 2', 'column status', '"9"']
- name: from-scada with two rows of one turbine and time
  files: {<<: *scada, s.csv: "time,turbine,power_kw,wind_speed,wind_direction,yaw_offset,status\n0,A,1000,8,270,0,0\n0,A,1000,8,270,0,0\n"}
  args: [dataset, from-scada, s.csv, --layout, row.yaml, --ti, '0.06', -o, out]
  refuse: ['line 3', 'a second row for turbine "A"']
- name: from-scada of a header alone
  files: {<<: *scada, s.csv: "time,turbine,power_kw,wind_speed,wind_direction,yaw_offset,status\n"}
  args: [dataset, from-scada, s.csv, --layout, row.yaml, --ti, '0.06', -o, out]
  refuse: ['s.csv', 'no rows']
- name: from-scada with every window flagged
  files: {<<: *scada, s.csv: "time,turbine,power_kw,wind_speed,wind_direction,yaw_offset,status\n0,A,1000,8,270,0,2\n0,B,500,6,270,0,0\n0,C,450,6,270,0,0\n"}
  args: [dataset, from-scada, s.csv, --layout, row.yaml, --ti, '0.06', -o, out]
  refuse: ['none of the 1 windows was kept', '1 flagged']
- name: from-scada with a yaw offset of 400
  files: {<<: *scada, s.csv: "time,turbine,power_kw,wind_speed,wind_direction,yaw_offset,status\n0,A,1000,8,270,400,0\n0,B,500,6,270,0,0\n0,C,450,6,270,0,0\n"}
  args: [dataset, from-scada, s.csv, --layout, row.yaml, --ti, '0.06', -o, out]
  refuse: ['none of the 1 windows was kept', '1 with gaps']
- name: calibrate without a dataset
  args: [calibrate, --data, nowhere, -o, c.yaml]
  refuse: ['nowhere']
- name: calibrate into a folder that does not exist
  args: [calibrate, --data, '{fixture:operation}', -o, no/c.yaml]
  refuse: ['no/c.yaml', 'no folder']
- name: calibrate an operation dataset
  args: [calibrate, --data, '{fixture:operation}', --rotor-average, centre, -o, c.yaml]
  answer: 'direction_bias'
- name: calibrate with added turbulence on a variant of fixed k
  args: [calibrate, --data, '{fixture:operation}', --variant, bastankhah, --turbulence, crespo-hernandez, -o, c.yaml]
  refuse: ['turbulence', 'niayifar']
- name: predict with a direction bias of 100
  files: {o.yaml: "tuning: {direction_bias: 100}\n"}
  args: [predict, --data, '{fixture:operation}', --objective, o.yaml]
  refuse: ['o.yaml: tuning', 'direction_bias', '[-45, 45]']
- name: predict with a NaN expansion scale
  files: {o.yaml: "tuning: {expansion_scale: .nan}\n"}
  args: [predict, --data, '{fixture:operation}', --objective, o.yaml]
  refuse: ['expansion_scale', 'NaN']
- name: predict with an unknown tuning key
  files: {o.yaml: "tuning: {wake_recovery: 2}\n"}
  args: [predict, --data, '{fixture:operation}', --objective, o.yaml]
  refuse: ['o.yaml', 'wake_recovery']
- name: predict with a surrogate given a wake tuning
  files: {o.yaml: "kind: surrogate\ntuning: {yaw_loss_exponent: 2}\n"}
  args: [predict, --data, '{fixture:operation}', --objective, o.yaml]
  refuse: ['objective.tuning', 'direction_bias']
- name: predict the held-out windows
  args: [predict, --data, '{fixture:operation}', --all]
  answer: 'farm RMSE'
- name: simulate with an exploration seed and no campaign with draws
  args: [simulate, --config, '{root}/config/controller.yaml', --plant-config, '{root}/config/plant.yaml', --minutes, '1', --exploration-seed, '3']
  refuse: ['--exploration-seed', 'random or dither']
- name: simulate with an objective and the oracle
  files: {o.yaml: "kind: wake_model\n"}
  args: [simulate, --config, '{root}/config/controller.yaml', --plant-config, '{root}/config/plant.yaml', --minutes, '1', --objective, o.yaml, --oracle]
  refuse: ['--oracle', 'cannot be used with']
- name: simulate with an objective of a 100 degree bias
  files: {o.yaml: "tuning: {direction_bias: 100}\n"}
  args: [simulate, --config, '{root}/config/controller.yaml', --plant-config, '{root}/config/plant.yaml', --minutes, '1', --objective, o.yaml]
  refuse: ['direction_bias', '[-45, 45]']
- name: controller config with a NaN direction bias
  files: {c.yaml: "layout: {root}/config/layouts/hornsrev1.yaml\nobjective: {tuning: {direction_bias: .nan}}\n"}
  args: [simulate, --plant-config, '{root}/config/plant.yaml', --minutes, '1', --config, c.yaml]
  refuse: ['objective: tuning', 'direction_bias', 'NaN']
- name: train with a prior and no model to start from
  files: {o.yaml: "kind: wake_model\n"}
  args: [train, --data, '{fixture:operation}', --prior, o.yaml, -o, m]
  refuse: ['--init']
- name: train a graph transformer with a prior
  files: {o.yaml: "kind: wake_model\n"}
  args: [train, --init, '{fixture:model}', --data, '{fixture:operation}', --prior, o.yaml, --steps, '1', -o, m]
  refuse: ['prior', 'only a residual model']
- name: train with a surrogate as the prior
  files: {o.yaml: "kind: surrogate\n"}
  args: [train, --init, '{fixture:residual}', --data, '{fixture:operation}', --prior, o.yaml, --steps, '1', -o, m]
  refuse: ['--prior', 'not a wake-model objective']
- name: predict with a deficit cutoff of 5
  files: {o.yaml: "deficit_cutoff: 5\n"}
  args: [predict, --data, '{fixture:operation}', --objective, o.yaml]
  refuse: ['o.yaml', 'deficit_cutoff', '(0, 0.1]']
