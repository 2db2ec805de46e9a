# farm-power: case files and turbine files a user might hand it. `c.json` is one good
# two-turbine case with one value made bad.
- name: yaw far beyond 90 degrees
  files: {c.json: '{"format": "pywake-golden-v1", "cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [1000, 0]}]}'}
  args: [farm-power, --cases, c.json]
  refuse: ['yaw[0]', '1000', '(-90, 90)']
- name: yaw 1e300
  files: {c.json: '{"format": "pywake-golden-v1", "cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 1e300]}]}'}
  args: [farm-power, --cases, c.json]
  refuse: ['yaw[1]', '(-90, 90)']
- name: yaw exactly 90 degrees
  files: {c.json: '{"format": "pywake-golden-v1", "cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [90, 0]}]}'}
  args: [farm-power, --cases, c.json]
  refuse: ['yaw[0]', '(-90, 90)']
- name: ws 1e308
  files: {c.json: '{"format": "pywake-golden-v1", "cases": [{"id": "c", "variant": "niayifar", "ws": 1e308, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'}
  args: [farm-power, --cases, c.json]
  refuse: ['ws', '(0, 70]']
- name: ws 1e6 m/s
  files: {c.json: '{"format": "pywake-golden-v1", "cases": [{"id": "c", "variant": "niayifar", "ws": 1e6, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'}
  args: [farm-power, --cases, c.json]
  refuse: ['ws', '1000000']
- name: negative ws
  files: {c.json: '{"format": "pywake-golden-v1", "cases": [{"id": "c", "variant": "niayifar", "ws": -8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'}
  args: [farm-power, --cases, c.json]
  refuse: ['ws', '-8']
- name: wd 1e20
  files: {c.json: '{"format": "pywake-golden-v1", "cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": 1e20, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'}
  args: [farm-power, --cases, c.json]
  refuse: ['wd', '[0, 360)']
- name: wd -90
  files: {c.json: '{"format": "pywake-golden-v1", "cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": -90, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'}
  args: [farm-power, --cases, c.json]
  refuse: ['wd', '-90', '[0, 360)']
- name: wd 400
  files: {c.json: '{"format": "pywake-golden-v1", "cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": 400, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'}
  args: [farm-power, --cases, c.json]
  refuse: ['wd', '400', '[0, 360)']
- name: ti zero
  files: {c.json: '{"format": "pywake-golden-v1", "cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": 270, "ti": 0, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'}
  args: [farm-power, --cases, c.json]
  refuse: ['ti', '(0, 1)']
- name: wrong format
  files: {c.json: '{"format": "floris-v4", "cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'}
  args: [farm-power, --cases, c.json]
  refuse: ['format', 'floris-v4', 'pywake-golden-v1']
- name: duplicate case ids
  files: {c.json: '{"format": "pywake-golden-v1", "cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}, {"id": "c", "variant": "niayifar", "ws": 9, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'}
  args: [farm-power, --cases, c.json]
  refuse: ['"c"', 'more than once']
- name: a case with no id
  files: {c.json: '{"format": "pywake-golden-v1", "cases": [{"variant": "niayifar", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'}
  args: [farm-power, --cases, c.json]
  refuse: ['case 0', 'id']
- name: an unknown case field
  files: {c.json: '{"format": "pywake-golden-v1", "cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0], "tilt": [5, 5]}]}'}
  args: [farm-power, --cases, c.json]
  refuse: ['tilt', 'unknown']
- name: malformed JSON
  files: {c.json: '{"format": "pywake-golden-v1", "cases": [{"id": "c",'}
  args: [farm-power, --cases, c.json]
  refuse: ['malformed', 'line 1']
- name: no such case file
  args: [farm-power, --cases, missing.json]
  refuse: ['missing.json', 'No such file']
- name: output into a missing directory
  files: {c.json: '{"format": "pywake-golden-v1", "cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'}
  args: [farm-power, --cases, c.json, -o, no/such/dir/out.json]
  refuse: ['no/such/dir/out.json']
- name: turbine ct up to 3
  files:
    c.json: '{"format": "pywake-golden-v1", "cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'
    t.yaml: "name: T\ndiameter: 80\nhub_height: 70\nws: [3, 10, 25]\npower: [0, 1000000, 2000000]\nct: [0.8, 3.0, 0.1]\n"
  args: [farm-power, --cases, c.json, --turbine, t.yaml]
  refuse: ['ct[1]', '3', '[0, 1]']
- name: turbine negative power
  files:
    c.json: '{"format": "pywake-golden-v1", "cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'
    t.yaml: "name: T\ndiameter: 80\nhub_height: 70\nws: [3, 10, 25]\npower: [0, -5, 2000000]\nct: [0.8, 0.8, 0.1]\n"
  args: [farm-power, --cases, c.json, --turbine, t.yaml]
  refuse: ['power', 'negative']
- name: turbine speeds not increasing
  files:
    c.json: '{"format": "pywake-golden-v1", "cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'
    t.yaml: "name: T\ndiameter: 80\nhub_height: 70\nws: [3, 25, 10]\npower: [0, 1000000, 2000000]\nct: [0.8, 0.8, 0.1]\n"
  args: [farm-power, --cases, c.json, --turbine, t.yaml]
  refuse: ['ws', 'strictly increasing']
- name: turbine of zero diameter
  files:
    c.json: '{"format": "pywake-golden-v1", "cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'
    t.yaml: "name: T\ndiameter: 0\nhub_height: 70\nws: [3, 10, 25]\npower: [0, 1000000, 2000000]\nct: [0.8, 0.8, 0.1]\n"
  args: [farm-power, --cases, c.json, --turbine, t.yaml]
  refuse: ['diameter', '0']
- name: turbine file with an unknown key
  files:
    c.json: '{"format": "pywake-golden-v1", "cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'
    t.yaml: "name: T\ndiameter: 80\nhub_height: 70\nws: [3, 10, 25]\npower: [0, 1000000, 2000000]\nct: [0.8, 0.8, 0.1]\ncp: [1, 2, 3]\n"
  args: [farm-power, --cases, c.json, --turbine, t.yaml]
  refuse: ['t.yaml', 'cp']
- name: surrogate with NaN weights
  copy: [model]
  damage: nan_weights
  files: {c.json: '{"format": "pywake-golden-v1", "cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'}
  args: [farm-power, --cases, c.json, --backend, surrogate, --model, model]
  refuse: ['model.safetensors', 'not finite']
- name: surrogate with 1e30 weights
  copy: [model]
  damage: huge_weights
  files: {c.json: '{"format": "pywake-golden-v1", "cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'}
  args: [farm-power, --cases, c.json, --backend, surrogate, --model, model]
  refuse: ['model', 'reference case']
- name: surrogate directory missing
  files: {c.json: '{"format": "pywake-golden-v1", "cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'}
  args: [farm-power, --cases, c.json, --backend, surrogate, --model, nomodel]
  refuse: ['nomodel']
- name: an unparseable log filter level
  args: [--log, 'not a level', farm-power]
  refuse: ['--log', 'not a level']
- name: ti 1
  files: {c.json: '{"cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": 270, "ti": 1, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'}
  args: [farm-power, --cases, c.json]
  refuse: ['ti', '(0, 1)']
- name: x and y of different lengths
  files: {c.json: '{"cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0], "yaw": [0, 0]}]}'}
  args: [farm-power, --cases, c.json]
  refuse: ['y', 'has 1 values but x has 2']
- name: cases not an array
  files: {c.json: '{"cases": {"id": "c"}}'}
  args: [farm-power, --cases, c.json]
  refuse: ['cases', 'must be an array']
- name: no cases at all
  files: {c.json: '{"cases": []}'}
  args: [farm-power, --cases, c.json]
  refuse: ['no case']
- name: an unknown variant
  files: {c.json: '{"cases": [{"id": "c", "variant": "jensen", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'}
  args: [farm-power, --cases, c.json]
  refuse: ['unknown variant "jensen"']
- name: an unknown rotor average
  files: {c.json: '{"cases": [{"id": "c", "variant": "niayifar", "rotor_average": "gq9x9", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'}
  args: [farm-power, --cases, c.json]
  refuse: ['rotor_average', 'gq9x9']
- name: a case that is not an object
  files: {c.json: '{"cases": [42]}'}
  args: [farm-power, --cases, c.json]
  refuse: ['case 0', 'not a JSON object']
- name: a yaw given as a string
  files: {c.json: '{"cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": ["ten", 0]}]}'}
  args: [farm-power, --cases, c.json]
  refuse: ['yaw[0]', 'must be a number']
- name: a ws given as a string
  files: {c.json: '{"cases": [{"id": "c", "variant": "niayifar", "ws": "8", "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'}
  args: [farm-power, --cases, c.json]
  refuse: ['ws', 'must be a number']
- name: an empty id
  files: {c.json: '{"cases": [{"id": "", "variant": "niayifar", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'}
  args: [farm-power, --cases, c.json]
  refuse: ['case 0', 'id']
- name: a missing turbine file
  files: {c.json: '{"cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'}
  args: [farm-power, --cases, c.json, --turbine, none.yaml]
  refuse: ['none.yaml', 'No such file']
- name: a turbine table of one speed
  files:
    c.json: '{"cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'
    t.yaml: "name: T\ndiameter: 80\nhub_height: 70\nws: [3]\npower: [0]\nct: [0.8]\n"
  args: [farm-power, --cases, c.json, --turbine, t.yaml]
  refuse: ['ws', 'at least two speeds']
- name: a turbine with a negative hub height
  files:
    c.json: '{"cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'
    t.yaml: "name: T\ndiameter: 80\nhub_height: -70\nws: [3, 10, 25]\npower: [0, 1000000, 2000000]\nct: [0.8, 0.8, 0.1]\n"
  args: [farm-power, --cases, c.json, --turbine, t.yaml]
  refuse: ['hub_height', '-70']
- name: a power table shorter than the speeds
  files:
    c.json: '{"cases": [{"id": "c", "variant": "niayifar", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'
    t.yaml: "name: T\ndiameter: 80\nhub_height: 70\nws: [3, 10, 25]\npower: [0, 1000000]\nct: [0.8, 0.8, 0.1]\n"
  args: [farm-power, --cases, c.json, --turbine, t.yaml]
  refuse: ['power', 'has 2 entries but ws has 3']
- name: the surrogate without cases
  args: [farm-power, --backend, surrogate, --model, '{root}/models/wakesteer-cpu']
  refuse: ['--cases']
- name: a log filter of an unknown level
  args: [--log, 'wakesteer=loud', farm-power]
  refuse: ['--log', 'wakesteer=loud']
- name: an unknown command
  args: [steer-everything]
  refuse: ["unrecognized subcommand 'steer-everything'"]
- name: an unknown added turbulence
  files: {c.json: '{"cases": [{"id": "c", "variant": "niayifar", "turbulence": "jensen", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'}
  args: [farm-power, --cases, c.json]
  refuse: ['turbulence', 'jensen', 'crespo_hernandez']
- name: added turbulence on bastankhah
  files: {c.json: '{"cases": [{"id": "c", "variant": "bastankhah", "turbulence": "crespo_hernandez", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'}
  args: [farm-power, --cases, c.json]
  refuse: ['"c"', 'turbulence', 'niayifar']
- name: added turbulence answered
  files: {c.json: '{"cases": [{"id": "c", "variant": "niayifar", "turbulence": "crespo_hernandez", "ws": 8, "wd": 270, "ti": 0.06, "x": [0, 560], "y": [0, 0], "yaw": [0, 0]}]}'}
  args: [farm-power, --cases, c.json]
  answer: '"farm_power":'
# farm-power --series: a CSV case table on a layout. `l.yaml` is two turbines, A and B.
- name: a case table with a yaw of 200 degrees
  files:
    l.yaml: "turbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n"
    s.csv: "ws,wd,ti,A,B\n8,270,0.06,0,0\n8,270,0.06,200,0\n"
  args: [farm-power, --series, s.csv, --layout, l.yaml]
  refuse: ['line 3', 'A', '200', '(-90, 90)']
- name: a case table with a NaN yaw
  files:
    l.yaml: "turbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n"
    s.csv: "ws,wd,ti,A,B\n8,270,0.06,0,NaN\n"
  args: [farm-power, --series, s.csv, --layout, l.yaml]
  refuse: ['line 2', 'B', 'NaN', 'not finite']
- name: a case table with a negative speed
  files:
    l.yaml: "turbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n"
    s.csv: "ws,wd,ti,A,B\n-8,270,0.06,0,0\n"
  args: [farm-power, --series, s.csv, --layout, l.yaml]
  refuse: ['line 2', 'ws', '-8']
- name: a case table with a direction of 400
  files:
    l.yaml: "turbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n"
    s.csv: "ws,wd,ti,A,B\n8,400,0.06,0,0\n"
  args: [farm-power, --series, s.csv, --layout, l.yaml]
  refuse: ['wd', '400', '[0, 360)']
- name: a case table with a word for a number
  files:
    l.yaml: "turbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n"
    s.csv: "ws,wd,ti,A,B\n8,270,0.06,ten,0\n"
  args: [farm-power, --series, s.csv, --layout, l.yaml]
  refuse: ['line 2', 'A', '"ten" is not a number']
- name: a case table missing a turbine's column
  files:
    l.yaml: "turbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n"
    s.csv: "ws,wd,ti,A\n8,270,0.06,0\n"
  args: [farm-power, --series, s.csv, --layout, l.yaml]
  refuse: ['header', 'missing the column "B"']
- name: a case table with a column the layout lacks
  files:
    l.yaml: "turbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n"
    s.csv: "ws,wd,ti,A,B,tilt\n8,270,0.06,0,0,5\n"
  args: [farm-power, --series, s.csv, --layout, l.yaml]
  refuse: ['"tilt"', 'neither']
- name: a case table with a column twice
  files:
    l.yaml: "turbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n"
    s.csv: "ws,wd,ti,A,B,A\n8,270,0.06,0,0,0\n"
  args: [farm-power, --series, s.csv, --layout, l.yaml]
  refuse: ['"A" appears twice']
- name: a case table row with too few fields
  files:
    l.yaml: "turbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n"
    s.csv: "ws,wd,ti,A,B\n8,270,0.06,0,0\n8,270,0.06\n"
  args: [farm-power, --series, s.csv, --layout, l.yaml]
  refuse: ['line 3', 'has 3 fields, the header 5']
- name: a case table of a header only
  files:
    l.yaml: "turbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n"
    s.csv: "ws,wd,ti,A,B\n"
  args: [farm-power, --series, s.csv, --layout, l.yaml]
  refuse: ['no row']
- name: a case table without its layout
  files: {s.csv: "ws,wd,ti,A,B\n8,270,0.06,0,0\n"}
  args: [farm-power, --series, s.csv]
  refuse: ['--layout']
- name: a case table and a case file at once
  files: {s.csv: "ws,wd,ti,A,B\n8,270,0.06,0,0\n"}
  args: [farm-power, --series, s.csv, --cases, c.json, --layout, l.yaml]
  refuse: ['--cases', '--series']
- name: per-turbine columns for a case file
  args: [farm-power, --cases, c.json, --per-turbine]
  refuse: ['--series']
- name: a good case table
  files:
    l.yaml: "turbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n"
    s.csv: "id,ws,wd,ti,A,B\nfirst,8,270,0.06,20,0\n"
  args: [farm-power, --series, s.csv, --layout, l.yaml, --rotor-average, centre]
  answer: 'first,8.0,270.0,0.06,'
