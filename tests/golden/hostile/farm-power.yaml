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
