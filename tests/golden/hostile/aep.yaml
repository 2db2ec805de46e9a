# aep, its site file and its yaw table; yaw-table and its progress file.
- name: a site with a NaN Weibull scale
  files: {s.yaml: "name: s\nti: 0.1\nsectors: {frequency: [1, 1], weibull_a: [.nan, 9], weibull_k: [2, 2]}\n"}
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, s.yaml, --wd-step, 90]
  refuse: ['sectors.weibull_a[0]', 'NaN']
- name: a site where the wind never blows
  files: {s.yaml: "name: s\nti: 0.1\nsectors: {frequency: [0, 0], weibull_a: [9, 9], weibull_k: [2, 2]}\n"}
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, s.yaml, --wd-step, 90]
  refuse: ['sectors.frequency', 'never blows']
- name: a site with a negative frequency
  files: {s.yaml: "name: s\nti: 0.1\nsectors: {frequency: [-1, 3], weibull_a: [9, 9], weibull_k: [2, 2]}\n"}
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, s.yaml, --wd-step, 90]
  refuse: ['sectors.frequency[0]', '-1']
- name: a site with more scales than sectors
  files: {s.yaml: "name: s\nti: 0.1\nsectors: {frequency: [1, 1], weibull_a: [9, 9, 9], weibull_k: [2, 2]}\n"}
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, s.yaml, --wd-step, 90]
  refuse: ['sectors.weibull_a', '3 values for 2 sectors']
- name: a site with no sectors
  files: {s.yaml: "name: s\nti: 0.1\nsectors: {frequency: [], weibull_a: [], weibull_k: []}\n"}
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, s.yaml, --wd-step, 90]
  refuse: ['sectors.frequency', '0 is outside']
- name: a site with 1000 sectors
  files: {s.yaml: "name: s\nti: 0.1\nsectors: {frequency: [1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1], weibull_a: [9], weibull_k: [2]}\n"}
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, s.yaml]
  refuse: ['sectors.frequency', '1000 is outside']
- name: a site TI of 1.5
  files: {s.yaml: "name: s\nti: 1.5\nsectors: {frequency: [1, 1], weibull_a: [9, 9], weibull_k: [2, 2]}\n"}
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, s.yaml, --wd-step, 90]
  refuse: ['ti', '1.5']
- name: a site with a TI per sector of the wrong length
  files: {s.yaml: "name: s\nti: [0.1, 0.1, 0.1]\nsectors: {frequency: [1, 1], weibull_a: [9, 9], weibull_k: [2, 2]}\n"}
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, s.yaml, --wd-step, 90]
  refuse: ['ti', '3 values for 2 sectors']
- name: a site with a Weibull shape of 0
  files: {s.yaml: "name: s\nti: 0.1\nsectors: {frequency: [1, 1], weibull_a: [9, 9], weibull_k: [0, 2]}\n"}
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, s.yaml, --wd-step, 90]
  refuse: ['sectors.weibull_k[0]', '(0, 20]']
- name: a site with an unknown key
  files: {s.yaml: "name: s\nti: 0.1\nshear: 0.14\nsectors: {frequency: [1], weibull_a: [9], weibull_k: [2]}\n"}
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, s.yaml, --wd-step, 90]
  refuse: ['s.yaml', 'unknown field `shear`']
- name: no site file
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, nowhere.yaml]
  refuse: ['nowhere.yaml', 'No such file']
- name: direction step 0
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, '{root}/config/sites/hornsrev1.yaml', --wd-step, 0]
  refuse: ['wd_step', '0']
- name: direction step not dividing 360
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, '{root}/config/sites/hornsrev1.yaml', --wd-step, 7]
  refuse: ['wd_step', 'does not divide 360']
- name: direction step NaN
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, '{root}/config/sites/hornsrev1.yaml', --wd-step, nan]
  refuse: ['wd_step', 'NaN']
- name: speeds backwards
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, '{root}/config/sites/hornsrev1.yaml', --ws, '12..4']
  refuse: ['ws', 'runs backwards']
- name: speeds from zero
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, '{root}/config/sites/hornsrev1.yaml', --ws, '0..3']
  refuse: ['ws[0]', '(0, 70]']
- name: a billion speeds
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, '{root}/config/sites/hornsrev1.yaml', --ws, '1..1e9']
  refuse: ['ws', 'more than 1000 speeds']
- name: speeds not numbers
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, '{root}/config/sites/hornsrev1.yaml', --ws, 'a..b']
  refuse: ['ws', 'not a wind speed']
- name: TI override of 0
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, '{root}/config/sites/hornsrev1.yaml', --ti, 0]
  refuse: ['ti', '(0, 1)']
- name: a yaw table of another farm
  files:
    row.yaml: "turbine: {root}/config/turbines/v80.yaml\nturbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n"
    t.json: '{"turbine_ids": ["A", "C"], "spec": {"wd_step": 180.0, "speeds": [8.0], "ti": 0.06, "bounds": [-30.0, 30.0], "wd_std": null, "evaluations": 10, "variant": "niayifar", "rotor_average": "gq4x4"}, "bins": [{"wd": 0.0, "ws": 8.0, "gain": 0.0, "yaw": [0.0, 0.0]}, {"wd": 180.0, "ws": 8.0, "gain": 0.0, "yaw": [0.0, 0.0]}]}'
  args: [aep, --layout, row.yaml, --site, '{root}/config/sites/hornsrev1.yaml', --yaw-table, t.json]
  refuse: ['t.json', 'turbine 1 is "C", the farm''s is "B"']
- name: a yaw table with an offset beyond its bounds
  files:
    row.yaml: "turbine: {root}/config/turbines/v80.yaml\nturbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n"
    t.json: '{"turbine_ids": ["A", "B"], "spec": {"wd_step": 180.0, "speeds": [8.0], "ti": 0.06, "bounds": [-30.0, 30.0], "wd_std": null, "evaluations": 10, "variant": "niayifar", "rotor_average": "gq4x4"}, "bins": [{"wd": 0.0, "ws": 8.0, "gain": 0.0, "yaw": [45.0, 0.0]}, {"wd": 180.0, "ws": 8.0, "gain": 0.0, "yaw": [0.0, 0.0]}]}'
  args: [aep, --layout, row.yaml, --site, '{root}/config/sites/hornsrev1.yaml', --yaw-table, t.json]
  refuse: ['t.json', 'bins[0].yaw[0]', '45']
- name: a yaw table missing a bin
  files:
    row.yaml: "turbine: {root}/config/turbines/v80.yaml\nturbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n"
    t.json: '{"turbine_ids": ["A", "B"], "spec": {"wd_step": 180.0, "speeds": [8.0], "ti": 0.06, "bounds": [-30.0, 30.0], "wd_std": null, "evaluations": 10, "variant": "niayifar", "rotor_average": "gq4x4"}, "bins": [{"wd": 0.0, "ws": 8.0, "gain": 0.0, "yaw": [0.0, 0.0]}]}'
  args: [aep, --layout, row.yaml, --site, '{root}/config/sites/hornsrev1.yaml', --yaw-table, t.json]
  refuse: ['t.json', '1 bins for 2 directions']
- name: a yaw table that is not JSON
  files:
    t.json: 'wd,ws,gain_pct,A,B'
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, '{root}/config/sites/hornsrev1.yaml', --yaw-table, t.json]
  refuse: ['t.json', 'expected value']
- name: a two-turbine row on a one-sector site
  files:
    row.yaml: "turbine: {root}/config/turbines/v80.yaml\nturbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n"
    s.yaml: "name: one\nti: 0.06\nsectors: {frequency: [1], weibull_a: [9], weibull_k: [2]}\n"
  args: [aep, --layout, row.yaml, --site, s.yaml, --wd-step, 90, --json]
  answer: '"aep_no_wake_gwh"'
- name: a rose drawn into no folder
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, '{root}/config/sites/hornsrev1.yaml', --plot, nowhere/rose.png]
  refuse: ['nowhere/rose.png', 'no folder']
- name: a table's map drawn into no folder
  args: [yaw-table, --layout, '{root}/config/layouts/hornsrev1.yaml', --ti, 0.06, -o, t.json, --plot, nowhere/map.png]
  refuse: ['nowhere/map.png', 'no folder']
- name: a yaw table written as CSV
  args: [yaw-table, --layout, '{root}/config/layouts/hornsrev1.yaml', --ti, 0.06, -o, t.csv]
  refuse: ['t.csv', 'written as .json']
- name: a yaw table into no folder
  args: [yaw-table, --layout, '{root}/config/layouts/hornsrev1.yaml', --ti, 0.06, -o, nowhere/t.json]
  refuse: ['nowhere', 'no folder']
- name: a yaw table at TI 2
  args: [yaw-table, --layout, '{root}/config/layouts/hornsrev1.yaml', --ti, 2, -o, t.json]
  refuse: ['ti', '(0, 1)']
- name: a yaw table of no evaluations
  args: [yaw-table, --layout, '{root}/config/layouts/hornsrev1.yaml', --ti, 0.06, --evaluations, 0, -o, t.json]
  refuse: ['evaluations', '0 is outside']
- name: a yaw table bounded beyond 90 degrees
  args: [yaw-table, --layout, '{root}/config/layouts/hornsrev1.yaml', --ti, 0.06, --yaw-min, -120, -o, t.json]
  refuse: ['yaw_min', '-120']
- name: a robust yaw table of 40 degrees' spread
  args: [yaw-table, --layout, '{root}/config/layouts/hornsrev1.yaml', --ti, 0.06, --wd-std, 40, -o, t.json]
  refuse: ['wd_std', '40']
- name: a yaw table over another spec's progress
  files:
    .t.json.progress: "{\"turbine_ids\": [\"A\"], \"spec\": {\"wd_step\": 180.0, \"speeds\": [8.0], \"ti\": 0.06, \"bounds\": [-30.0, 30.0], \"wd_std\": null, \"evaluations\": 10, \"variant\": \"niayifar\", \"rotor_average\": \"gq4x4\"}}\n"
  args: [yaw-table, --layout, '{root}/config/layouts/hornsrev1.yaml', --ti, 0.06, -o, t.json]
  refuse: ['.t.json.progress', 'another farm or spec']
- name: a yaw table over a damaged progress file
  files:
    .t.json.progress: 'not json'
  args: [yaw-table, --layout, '{root}/config/layouts/hornsrev1.yaml', --ti, 0.06, -o, t.json]
  refuse: ['.t.json.progress', 'not a yaw-table progress file']
- name: a small yaw table
  files:
    row.yaml: "turbine: {root}/config/turbines/v80.yaml\nturbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n"
  args: [yaw-table, --layout, row.yaml, --ws, '8..9', --wd-step, 90, --ti, 0.06, --evaluations, 40, -o, t.json]
  answer: '8 bins (4 directions × 2 speeds'
- name: a one-speed site that also gives Weibull columns
  files: {s.yaml: "name: s\nti: 0.1\nsectors: {frequency: [1, 1], weibull_a: [9, 9], weibull_k: [2, 2], speed: 9.8}\n"}
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, s.yaml]
  refuse: ['s.yaml', 'one or the other']
- name: a site with neither Weibull columns nor a speed
  files: {s.yaml: "name: s\nti: 0.1\nsectors: {frequency: [1, 1]}\n"}
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, s.yaml]
  refuse: ['s.yaml', 'or one speed']
- name: a one-speed site at a NaN speed
  files: {s.yaml: "name: s\nti: 0.1\nsectors: {frequency: [1, 1], speed: .nan}\n"}
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, s.yaml]
  refuse: ['sectors.speed', 'NaN']
- name: a one-speed site asked for other speeds
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, '{root}/config/sites/iea37.yaml', --ws, 4..12]
  refuse: ['ws', '9.8 m/s only']
- name: IEA 37's site, its variant and a V80 farm
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, '{root}/config/sites/iea37.yaml', --variant, iea37, --rotor-average, centre]
  answer: '16 flow cases'
- name: a cubic turbine that also gives tables
  files:
    t.yaml: "name: t\ndiameter: 130\nhub_height: 110\nws: [4, 25]\npower: [0, 3e6]\nct: [0.8, 0.8]\ncubic: {cut_in: 4, rated_speed: 9.8, cut_out: 25, rated_power: 3.35e6, ct: 0.8}\n"
    l.yaml: "turbine: t.yaml\nturbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 650, y: 0}\n"
  args: [aep, --layout, l.yaml, --site, '{root}/config/sites/iea37.yaml']
  refuse: ['t.yaml', 'one or the other']
- name: a cubic turbine rated below its cut-in
  files:
    t.yaml: "name: t\ndiameter: 130\nhub_height: 110\ncubic: {cut_in: 10, rated_speed: 9.8, cut_out: 25, rated_power: 3.35e6, ct: 0.8}\n"
    l.yaml: "turbine: t.yaml\nturbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 650, y: 0}\n"
  args: [aep, --layout, l.yaml, --site, '{root}/config/sites/iea37.yaml']
  refuse: ['t.yaml', 'cut_in < rated_speed']
- name: a cubic turbine of thrust 3
  files:
    t.yaml: "name: t\ndiameter: 130\nhub_height: 110\ncubic: {cut_in: 4, rated_speed: 9.8, cut_out: 25, rated_power: 3.35e6, ct: 3}\n"
    l.yaml: "turbine: t.yaml\nturbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 650, y: 0}\n"
  args: [aep, --layout, l.yaml, --site, '{root}/config/sites/iea37.yaml']
  refuse: ['cubic.ct', '3']
- name: a turbine with no curves
  files:
    t.yaml: "name: t\ndiameter: 130\nhub_height: 110\n"
    l.yaml: "turbine: t.yaml\nturbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 650, y: 0}\n"
  args: [aep, --layout, l.yaml, --site, '{root}/config/sites/iea37.yaml']
  refuse: ['t.yaml', 'needs its curves']
- name: a direction uncertainty of 100 degrees
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, '{root}/config/sites/hornsrev1.yaml', --wd-std, 100]
  refuse: ['wd_std', '100']
- name: a NaN direction uncertainty
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, '{root}/config/sites/hornsrev1.yaml', --wd-std, NaN]
  refuse: ['wd_std', 'NaN']
- name: a seed table of other bins
  files:
    row.yaml: "turbine: {root}/config/turbines/v80.yaml\nturbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n"
    t.json: '{"turbine_ids": ["A", "B"], "spec": {"wd_step": 180.0, "speeds": [8.0], "ti": 0.06, "bounds": [-30.0, 30.0], "wd_std": null, "evaluations": 10, "variant": "niayifar", "rotor_average": "gq4x4"}, "bins": [{"wd": 0.0, "ws": 8.0, "gain": 0.0, "yaw": [0.0, 0.0]}, {"wd": 180.0, "ws": 8.0, "gain": 0.0, "yaw": [0.0, 0.0]}]}'
  args: [yaw-table, --layout, row.yaml, --ti, 0.06, --ws, 8, --wd-step, 90, --seed, t.json, -o, r.json]
  refuse: ['seed table', 'are not this table''s']
- name: a seed table of another farm
  files:
    row.yaml: "turbine: {root}/config/turbines/v80.yaml\nturbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n"
    t.json: '{"turbine_ids": ["A", "C"], "spec": {"wd_step": 180.0, "speeds": [8.0], "ti": 0.06, "bounds": [-30.0, 30.0], "wd_std": null, "evaluations": 10, "variant": "niayifar", "rotor_average": "gq4x4"}, "bins": [{"wd": 0.0, "ws": 8.0, "gain": 0.0, "yaw": [0.0, 0.0]}, {"wd": 180.0, "ws": 8.0, "gain": 0.0, "yaw": [0.0, 0.0]}]}'
  args: [yaw-table, --layout, row.yaml, --ti, 0.06, --ws, 8, --wd-step, 180, --seed, t.json, -o, r.json]
  refuse: ['turbine 1 is "C"']
- name: a robust table seeded from a deterministic one
  files:
    row.yaml: "turbine: {root}/config/turbines/v80.yaml\nturbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n"
    t.json: '{"turbine_ids": ["A", "B"], "spec": {"wd_step": 180.0, "speeds": [8.0], "ti": 0.06, "bounds": [-30.0, 30.0], "wd_std": null, "evaluations": 10, "variant": "niayifar", "rotor_average": "gq4x4"}, "bins": [{"wd": 0.0, "ws": 8.0, "gain": 0.0, "yaw": [0.0, 0.0]}, {"wd": 180.0, "ws": 8.0, "gain": 0.0, "yaw": [0.0, 0.0]}]}'
  args: [yaw-table, --layout, row.yaml, --ti, 0.06, --ws, 8, --wd-step, 180, --wd-std, 3, --seed, t.json, -o, r.json]
  answer: 'wrote r.json'
- name: a wind time series with a NaN speed
  files: {w.csv: "t,speed,direction,ti\n0,8,270,0.06\n600,nan,270,0.06\n"}
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, w.csv]
  refuse: ['w.csv', 'row 2', 'ws']
- name: a wind time series with flow-case options
  files: {w.csv: "t,speed,direction,ti\n0,8,270,0.06\n"}
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, w.csv, --wd-step, 10]
  refuse: ['--wd-step', 'time series']
- name: a wind time series without its header
  files: {w.csv: "0,8,270,0.06\n"}
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, w.csv]
  refuse: ['w.csv', 'header']
- name: a wind time series of one row
  files: {w.csv: "t,speed,direction,ti\n0,8,270,0.06\n"}
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, w.csv]
  answer: '1 flow cases'
- name: a TI curve with more values than speeds
  files: {s.yaml: "name: s\nti: {ws: [4, 12], ti: [0.1, 0.08, 0.07]}\nsectors: {frequency: [1, 1], weibull_a: [9, 9], weibull_k: [2, 2]}\n"}
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, s.yaml, --wd-step, 90]
  refuse: ['ti.ti', '3 values for 2 speeds']
- name: a TI curve whose speeds fall
  files: {s.yaml: "name: s\nti: {ws: [12, 4], ti: [0.1, 0.08]}\nsectors: {frequency: [1, 1], weibull_a: [9, 9], weibull_k: [2, 2]}\n"}
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, s.yaml, --wd-step, 90]
  refuse: ['ti.ws[1]', 'increase']
- name: a TI curve with a NaN
  files: {s.yaml: "name: s\nti: {ws: [4, 12], ti: [.nan, 0.08]}\nsectors: {frequency: [1, 1], weibull_a: [9, 9], weibull_k: [2, 2]}\n"}
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, s.yaml, --wd-step, 90]
  refuse: ['ti.ti[0]', 'NaN']
- name: a TI given as words
  files: {s.yaml: "name: s\nti: low\nsectors: {frequency: [1, 1], weibull_a: [9, 9], weibull_k: [2, 2]}\n"}
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --site, s.yaml, --wd-step, 90]
  refuse: ['s.yaml', 'a TI, one per sector']
- name: added turbulence on the IEA 37 variant
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --variant, iea37, --turbulence, crespo-hernandez, --wd-step, 90]
  refuse: ['turbulence', 'niayifar']
- name: an added turbulence it lacks
  args: [aep, --layout, '{root}/config/layouts/hornsrev1.yaml', --turbulence, jensen]
  refuse: ['--turbulence', 'jensen', 'crespo-hernandez']
