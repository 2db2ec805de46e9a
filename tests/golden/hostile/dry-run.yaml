# dry-run (and run, which loads the same configuration): controller.yaml keys and wind series.
# `c.yaml` is the shipped configuration on a three-turbine row with one key changed;
# `w.csv` is a minute of steady wind.
- name: yaw_max 250
  files: &farm
    row.yaml: "turbine: {root}/config/turbines/v80.yaml\nturbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n  - {id: C, x: 1120, y: 0}\n"
    w.csv: "t,speed,direction,ti\n0,8,270,0.06\n30,8,270,0.06\n60,8,270,0.06\n"
    c.yaml: "layout: row.yaml\ncontrol: {yaw_max: 250}\n"
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['yaw_max', '250', '(-90, 90)']
- name: a hundred million points per pass
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {optimiser: {kind: serial-refine, passes: [100000001]}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['passes[0]', '100000001']
- name: a one-point pass
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {optimiser: {kind: serial-refine, passes: [1]}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['passes[0]', '≥ 2']
- name: anytime rounds of a million points
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {optimiser: {kind: anytime, passes: [1000000, 4]}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['passes[0]', '1000000']
- name: GA of a billion
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {optimiser: {kind: ga, population: 1000000000}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['population', '1000000000']
- name: zero evaluation budget
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {budget_evaluations: 0}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['budget_evaluations', '0']
- name: zero time budget
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {budget_seconds: 0}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['budget_seconds', '0']
- name: negative re-optimisation threshold
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {reoptimise_direction: -2}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['reoptimise_direction', '-2']
- name: NaN speed threshold
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {reoptimise_speed: .nan}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['reoptimise_speed', 'NaN']
- name: negative filter window
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {filter_seconds: -60}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['control: filter_seconds', '-60']
- name: zero wind timeout
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {wind_timeout: 0}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['wind_timeout', '0']
- name: zero max step
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {max_step: 0}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['max_step', '0']
- name: ramp out of order
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {ramp: {start: 10, full: 5, fade: 10, stop: 13}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['ramp']
- name: a nanosecond setpoint period
  files: {<<: *farm, c.yaml: "layout: row.yaml\nsetpoint_period: 1.0e-9\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['setpoint_period', '0.000000001']
- name: a control period shorter than the setpoint period
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol_period: 0.5\nsetpoint_period: 1\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['control_period', 'setpoint_period']
- name: a rejoin after a tenth of a second
  files: {<<: *farm, c.yaml: "layout: row.yaml\nrejoin_after: 0.1\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['rejoin_after', '0.1']
- name: a rejoin after NaN seconds
  files: {<<: *farm, c.yaml: "layout: row.yaml\nrejoin_after: .nan\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['rejoin_after']
- name: zero control period
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol_period: 0\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['control_period']
- name: a YAML syntax error
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {yaw_max: 20\nhello: 1\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['c.yaml', 'yaw_max', 'line 2']
- name: an unknown key
  files: {<<: *farm, c.yaml: "layout: row.yaml\nhello: 1\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['c.yaml', 'hello']
- name: a wrong type
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol_period: ten\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['c.yaml', 'control_period']
- name: an invalid topic name
  files: {<<: *farm, c.yaml: "layout: row.yaml\ntopics: {yaw_setpoints: 'not a topic'}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['yaw_setpoints', 'not a topic']
- name: zero rotation size
  files: {<<: *farm, c.yaml: "layout: row.yaml\nrecording: {rotate_megabytes: 0}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['rotate_megabytes']
- name: a missing layout
  files: {<<: *farm, c.yaml: "layout: none.yaml\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['none.yaml']
- name: a surrogate with NaN weights
  copy: [model]
  damage: nan_weights
  files: {<<: *farm, c.yaml: "layout: row.yaml\nobjective: {kind: surrogate, model: model}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['model.safetensors', 'not finite']
- name: a surrogate with 1e30 weights
  copy: [model]
  damage: huge_weights
  files: {<<: *farm, c.yaml: "layout: row.yaml\nobjective: {kind: surrogate, model: model}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['model', 'reference case']
- name: an unknown unavailable turbine
  files: {<<: *farm, c.yaml: "layout: row.yaml\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv, --unavailable, NOPE]
  refuse: ['unavailable', 'NOPE']
- name: a wind gap of thirty million years
  files: {<<: *farm, c.yaml: "layout: row.yaml\n", w.csv: "t,speed,direction,ti\n0,8,270,0.06\n1e15,8,270,0.06\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['w.csv', 'line 3', '[-1000000000, 1000000000]']
- name: a wind gap of a day costs a few decisions
  files: {<<: *farm, c.yaml: "layout: row.yaml\nrecording: {dir: rec}\n", w.csv: "t,speed,direction,ti\n0,8,270,0.06\n86400,8,270,0.06\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  answer: '14 decisions (10 fallbacks)'
- name: wind times out of order
  files: {<<: *farm, c.yaml: "layout: row.yaml\n", w.csv: "t,speed,direction,ti\n10,8,270,0.06\n0,8,270,0.06\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['w.csv', 'line 3']
- name: a wind file without its header
  files: {<<: *farm, c.yaml: "layout: row.yaml\n", w.csv: "0,8,270,0.06\n10,8,270,0.06\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['w.csv', 'line 1']
- name: a wind file with a word for a number
  files: {<<: *farm, c.yaml: "layout: row.yaml\n", w.csv: "t,speed,direction,ti\n0,eight,270,0.06\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['w.csv', 'line 2', 'speed']
- name: an empty wind file
  files: {<<: *farm, c.yaml: "layout: row.yaml\n", w.csv: ""}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['w.csv']
- name: a recording directory under a file
  files: {<<: *farm, c.yaml: "layout: row.yaml\n", f: "x"}
  args: [dry-run, --config, c.yaml, --wind, w.csv, -o, f/rec]
  refuse: ['f/rec']
- name: run refuses an invalid topic before recording
  files: {<<: *farm, c.yaml: "layout: row.yaml\ntopics: {decision: 'bad topic'}\n"}
  args: [run, --config, c.yaml]
  refuse: ['decision', 'bad topic']
- name: run refuses yaw bounds beyond 90
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {yaw_min: -95}\n"}
  args: [run, --config, c.yaml]
  refuse: ['yaw_min', '-95']
- name: run refuses a domain id out of range
  files: {<<: *farm, c.yaml: "layout: row.yaml\n"}
  env: {ROS_DOMAIN_ID: "999"}
  args: [run, --config, c.yaml]
  refuse: ['ROS_DOMAIN_ID', '999']
- name: a negative hysteresis
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {hysteresis: -1}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['hysteresis', '-1']
- name: a NaN ramp
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {ramp: {start: .nan, full: 5, fade: 10, stop: 13}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['ramp.start', 'NaN']
- name: a topic depth of zero
  files: {<<: *farm, c.yaml: "layout: row.yaml\ntopics: {depth: 0}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['topics.depth', '0']
- name: a topic token starting with a digit
  files: {<<: *farm, c.yaml: "layout: row.yaml\ntopics: {clock: /1clock}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['topics.clock', 'digit']
- name: an unknown optimiser
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {optimiser: {kind: simulated-annealing}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['c.yaml', 'simulated-annealing']
- name: a GA crossover of 5
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {optimiser: {kind: ga, crossover: 5}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['crossover', '[0, 1]']
- name: a budget of a trillion evaluations
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {budget_evaluations: 1000000000000}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['budget_evaluations', '1000000000000']
- name: a zero rotation time
  files: {<<: *farm, c.yaml: "layout: row.yaml\nrecording: {rotate_minutes: 0}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['recording.rotate_minutes', '0']
- name: a surrogate directory that is missing
  files: {<<: *farm, c.yaml: "layout: row.yaml\nobjective: {kind: surrogate, model: nomodel}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['nomodel']
- name: a control period of a year
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol_period: 3.2e7\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['control_period', '32000000']
- name: a wind time beyond the clock's range
  files: {<<: *farm, c.yaml: "layout: row.yaml\n", w.csv: "t,speed,direction,ti\n-1e12,8,270,0.06\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['w.csv', 'line 2']
- name: a NaN wind time
  files: {<<: *farm, c.yaml: "layout: row.yaml\n", w.csv: "t,speed,direction,ti\nnan,8,270,0.06\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['w.csv', 'line 2', 'NaN']
- name: a missing configuration
  files: *farm
  args: [dry-run, --config, none.yaml, --wind, w.csv]
  refuse: ['none.yaml', 'No such file']
- name: bad wind rows are refused by the controller, not the file
  files: {<<: *farm, c.yaml: "layout: row.yaml\nrecording: {dir: rec}\n", w.csv: "t,speed,direction,ti\n0,8,270,0.06\n10,1e6,400,2\n20,8,270,0.06\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  answer: 'invalid messages: 1 wind'
- name: direction uncertainty of minus three degrees
  files: {<<: *farm, c.yaml: "layout: row.yaml\nobjective: {uncertainty: {wd_std: -3}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['uncertainty.wd_std', '-3']
- name: direction uncertainty neither a number nor estimate
  files: {<<: *farm, c.yaml: "layout: row.yaml\nobjective: {uncertainty: {wd_std: guess}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['estimate']
- name: direction uncertainty with a NaN sensor
  files: {<<: *farm, c.yaml: "layout: row.yaml\nobjective: {uncertainty: {wd_std: estimate, sensor_std: .nan}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['sensor_std', 'NaN']
- name: direction uncertainty spacing of a hundred degrees
  files: {<<: *farm, c.yaml: "layout: row.yaml\nobjective: {uncertainty: {spacing: 100}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['spacing', '100']
- name: direction spread over no time
  files: {<<: *farm, c.yaml: "layout: row.yaml\nobjective: {uncertainty: {spread_seconds: 0}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['uncertainty.spread_seconds', '0']
- name: direction spread over a year
  files: {<<: *farm, c.yaml: "layout: row.yaml\nobjective: {uncertainty: {spread_seconds: 3.2e7}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['uncertainty.spread_seconds', '32000000']
- name: negative dwell
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {min_dwell: -10}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['min_dwell', '-10']
- name: a negative travel price
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {travel_penalty: {energy_per_degree: -5, horizon: 600}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['travel_penalty.energy_per_degree', '-5']
- name: a travel price over no time
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {travel_penalty: {energy_per_degree: 50, horizon: 0}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['travel_penalty.horizon', '0']
- name: a NaN travel price
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {travel_penalty: {energy_per_degree: .nan, horizon: 600}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['travel_penalty.energy_per_degree', 'NaN']
- name: a travel price without its horizon
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {travel_penalty: {energy_per_degree: 50}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['horizon']
- name: a travel price on steady wind
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {travel_penalty: {energy_per_degree: 50, horizon: 600}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  answer: '0 fallbacks'
- name: estimated direction uncertainty on steady wind
  files: {<<: *farm, c.yaml: "layout: row.yaml\nobjective: {uncertainty: {wd_std: estimate, sensor_std: 1.0}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  answer: '0 fallbacks'
- name: a yaw table for the row, from the west
  files: {<<: *farm, c.yaml: "layout: row.yaml\nobjective: {uncertainty: null}\ncontrol: {optimiser: {kind: table, path: t.json}}\n", t.json: "{\"turbine_ids\":[\"A\",\"B\",\"C\"],\"spec\":{\"wd_step\":180.0,\"speeds\":[8.0],\"ti\":0.06,\"bounds\":[-25,25],\"wd_std\":null,\"evaluations\":100,\"variant\":\"niayifar\",\"rotor_average\":\"gq4x4\"},\"bins\":[{\"wd\":0.0,\"ws\":8.0,\"gain\":0.0,\"yaw\":[0.0,0.0,0.0]},{\"wd\":180.0,\"ws\":8.0,\"gain\":0.01,\"yaw\":[5.0,5.0,0.0]}]}"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  answer: '0 fallbacks'
- name: a yaw table for other turbines
  files: {<<: *farm, c.yaml: "layout: row.yaml\nobjective: {uncertainty: null}\ncontrol: {optimiser: {kind: table, path: t.json}}\n", t.json: "{\"turbine_ids\":[\"A\",\"B\",\"D\"],\"spec\":{\"wd_step\":180.0,\"speeds\":[8.0],\"ti\":0.06,\"bounds\":[-25,25],\"wd_std\":null,\"evaluations\":100,\"variant\":\"niayifar\",\"rotor_average\":\"gq4x4\"},\"bins\":[{\"wd\":0.0,\"ws\":8.0,\"gain\":0.0,\"yaw\":[0.0,0.0,0.0]},{\"wd\":180.0,\"ws\":8.0,\"gain\":0.01,\"yaw\":[5.0,5.0,0.0]}]}"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['t.json', 'turbine 2 is "D"']
- name: a yaw table made within wider bounds
  files: {<<: *farm, c.yaml: "layout: row.yaml\nobjective: {uncertainty: null}\ncontrol: {optimiser: {kind: table, path: t.json}}\n", t.json: "{\"turbine_ids\":[\"A\",\"B\",\"C\"],\"spec\":{\"wd_step\":180.0,\"speeds\":[8.0],\"ti\":0.06,\"bounds\":[-30,30],\"wd_std\":null,\"evaluations\":100,\"variant\":\"niayifar\",\"rotor_average\":\"gq4x4\"},\"bins\":[{\"wd\":0.0,\"ws\":8.0,\"gain\":0.0,\"yaw\":[0.0,0.0,0.0]},{\"wd\":180.0,\"ws\":8.0,\"gain\":0.01,\"yaw\":[5.0,5.0,0.0]}]}"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['[-30, 30]', '[-25, 25]']
- name: a yaw table missing a bin
  files: {<<: *farm, c.yaml: "layout: row.yaml\nobjective: {uncertainty: null}\ncontrol: {optimiser: {kind: table, path: t.json}}\n", t.json: "{\"turbine_ids\":[\"A\",\"B\",\"C\"],\"spec\":{\"wd_step\":180.0,\"speeds\":[8.0],\"ti\":0.06,\"bounds\":[-25,25],\"wd_std\":null,\"evaluations\":100,\"variant\":\"niayifar\",\"rotor_average\":\"gq4x4\"},\"bins\":[{\"wd\":0.0,\"ws\":8.0,\"gain\":0.0,\"yaw\":[0.0,0.0,0.0]}]}"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['t.json', '1 bins for 2 directions']
- name: a yaw table with an offset past its bounds
  files: {<<: *farm, c.yaml: "layout: row.yaml\nobjective: {uncertainty: null}\ncontrol: {optimiser: {kind: table, path: t.json}}\n", t.json: "{\"turbine_ids\":[\"A\",\"B\",\"C\"],\"spec\":{\"wd_step\":180.0,\"speeds\":[8.0],\"ti\":0.06,\"bounds\":[-25,25],\"wd_std\":null,\"evaluations\":100,\"variant\":\"niayifar\",\"rotor_average\":\"gq4x4\"},\"bins\":[{\"wd\":0.0,\"ws\":8.0,\"gain\":0.0,\"yaw\":[0.0,0.0,0.0]},{\"wd\":180.0,\"ws\":8.0,\"gain\":0.01,\"yaw\":[40.0,40.0,0.0]}]}"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['bins[1].yaw[0]', '40']
- name: a yaw table that is not JSON
  files: {<<: *farm, c.yaml: "layout: row.yaml\nobjective: {uncertainty: null}\ncontrol: {optimiser: {kind: table, path: t.json}}\n", t.json: "wd,ws\n0,8\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['t.json']
- name: a yaw table that is not there
  files: {<<: *farm, c.yaml: "layout: row.yaml\nobjective: {uncertainty: null}\ncontrol: {optimiser: {kind: table, path: t.json}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['t.json']
- name: a yaw table without its path
  files: {<<: *farm, c.yaml: "layout: row.yaml\nobjective: {uncertainty: null}\ncontrol: {optimiser: {kind: table}}\n", t.json: "{\"turbine_ids\":[\"A\",\"B\",\"C\"],\"spec\":{\"wd_step\":180.0,\"speeds\":[8.0],\"ti\":0.06,\"bounds\":[-25,25],\"wd_std\":null,\"evaluations\":100,\"variant\":\"niayifar\",\"rotor_average\":\"gq4x4\"},\"bins\":[{\"wd\":0.0,\"ws\":8.0,\"gain\":0.0,\"yaw\":[0.0,0.0,0.0]},{\"wd\":180.0,\"ws\":8.0,\"gain\":0.01,\"yaw\":[5.0,5.0,0.0]}]}"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['path']
- name: a yaw table with a stray key
  files: {<<: *farm, c.yaml: "layout: row.yaml\nobjective: {uncertainty: null}\ncontrol: {optimiser: {kind: table, path: t.json, passes: [9]}}\n", t.json: "{\"turbine_ids\":[\"A\",\"B\",\"C\"],\"spec\":{\"wd_step\":180.0,\"speeds\":[8.0],\"ti\":0.06,\"bounds\":[-25,25],\"wd_std\":null,\"evaluations\":100,\"variant\":\"niayifar\",\"rotor_average\":\"gq4x4\"},\"bins\":[{\"wd\":0.0,\"ws\":8.0,\"gain\":0.0,\"yaw\":[0.0,0.0,0.0]},{\"wd\":180.0,\"ws\":8.0,\"gain\":0.01,\"yaw\":[5.0,5.0,0.0]}]}"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['passes']
- name: a yaw table under direction uncertainty
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {optimiser: {kind: table, path: t.json}}\n", t.json: "{\"turbine_ids\":[\"A\",\"B\",\"C\"],\"spec\":{\"wd_step\":180.0,\"speeds\":[8.0],\"ti\":0.06,\"bounds\":[-25,25],\"wd_std\":null,\"evaluations\":100,\"variant\":\"niayifar\",\"rotor_average\":\"gq4x4\"},\"bins\":[{\"wd\":0.0,\"ws\":8.0,\"gain\":0.0,\"yaw\":[0.0,0.0,0.0]},{\"wd\":180.0,\"ws\":8.0,\"gain\":0.01,\"yaw\":[5.0,5.0,0.0]}]}"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['objective.uncertainty', 'null']
- name: a yaw table charged for travel
  files: {<<: *farm, c.yaml: "layout: row.yaml\nobjective: {uncertainty: null}\ncontrol: {travel_penalty: {energy_per_degree: 50, horizon: 600}, optimiser: {kind: table, path: t.json}}\n", t.json: "{\"turbine_ids\":[\"A\",\"B\",\"C\"],\"spec\":{\"wd_step\":180.0,\"speeds\":[8.0],\"ti\":0.06,\"bounds\":[-25,25],\"wd_std\":null,\"evaluations\":100,\"variant\":\"niayifar\",\"rotor_average\":\"gq4x4\"},\"bins\":[{\"wd\":0.0,\"ws\":8.0,\"gain\":0.0,\"yaw\":[0.0,0.0,0.0]},{\"wd\":180.0,\"ws\":8.0,\"gain\":0.01,\"yaw\":[5.0,5.0,0.0]}]}"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['travel_penalty']
- name: a random campaign of 120 degrees
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {exploration: {kind: random, seed: 1, dwell_seconds: 600, amplitude: 120}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['exploration.amplitude', '120', '(0, 90]']
- name: a toggle of NaN-long blocks
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {exploration: {kind: toggle, block_seconds: .nan}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['exploration.block_seconds', 'NaN']
- name: a campaign of an unknown kind
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {exploration: {kind: sweep}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['sweep', 'toggle', 'random']
- name: a random campaign without a seed
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {exploration: {kind: random, dwell_seconds: 600, amplitude: 10}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['seed']
- name: a random campaign with a stray key
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {exploration: {kind: random, seed: 1, dwell_seconds: 600, amplitude: 10, hold: 5}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['hold']
- name: a dither held for a negative dwell
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {exploration: {kind: dither, seed: 1, dwell_seconds: -600, amplitude: 8}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['exploration.dwell_seconds', '-600']
- name: a dither of infinite amplitude
  files: {<<: *farm, c.yaml: "layout: row.yaml\ncontrol: {exploration: {kind: dither, seed: 1, dwell_seconds: 600, amplitude: .inf}}\n"}
  args: [dry-run, --config, c.yaml, --wind, w.csv]
  refuse: ['exploration.amplitude', 'inf']
