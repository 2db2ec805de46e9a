# keystore and the nodes' security: bad keystores, enclave names, grants, `security:` keys and
# ROS 2's security variables. `c.yaml` and `p.yaml` are a controller and a plant on a
# three-turbine row with a `security:` section.
- name: keystore in a folder that is not empty
  files: {keys/notes.txt: "x"}
  args: [keystore, create, keys]
  refuse: ['keys', 'not empty']
- name: keystore where a file is
  files: {keys: "x"}
  args: [keystore, create, keys]
  refuse: ['keys']
- name: enclave in a folder that is not a keystore
  files: {keys/notes.txt: "x"}
  args: [keystore, enclave, keys, /wakesteer/controller]
  refuse: ['ca.cert.pem', 'not a keystore']
- name: enclave name without its leading slash
  args: [keystore, enclave, keys, wakesteer/controller]
  refuse: ['enclave', 'must start with /']
- name: enclave name climbing out of the keystore
  args: [keystore, enclave, keys, /wakesteer/../../etc]
  refuse: ['enclave', 'letters, digits']
- name: enclave of another name with no grants
  args: [keystore, enclave, keys, /stranger]
  refuse: ['/stranger', '--publish']
- name: enclave granted a topic with a space
  args: [keystore, enclave, keys, /stranger, --publish, /wind farm]
  refuse: ['publish', '/wind farm']
- name: enclave granted a node with a slash
  args: [keystore, enclave, keys, /stranger, --node, a/b]
  refuse: ['node', 'a/b']
- name: controller secured by a keystore that is not there
  files: &farm
    row.yaml: "turbine: {root}/config/turbines/v80.yaml\nturbines:\n  - {id: A, x: 0, y: 0}\n  - {id: B, x: 560, y: 0}\n  - {id: C, x: 1120, y: 0}\n"
    c.yaml: "layout: row.yaml\nsecurity: {keystore: keys}\n"
  args: [run, --config, c.yaml]
  refuse: ['security', 'ca.cert.pem', 'not a keystore']
- name: controller security with an unknown key
  files: {<<: *farm, c.yaml: "layout: row.yaml\nsecurity: {keystore: keys, password: x}\n"}
  args: [run, --config, c.yaml]
  refuse: ['password']
- name: controller security with an unknown strategy
  files: {<<: *farm, c.yaml: "layout: row.yaml\nsecurity: {keystore: keys, strategy: strict}\n"}
  args: [run, --config, c.yaml]
  refuse: ['strict', 'enforce']
- name: controller security enclave outside the keystore
  files: {<<: *farm, c.yaml: "layout: row.yaml\nsecurity: {keystore: keys, enclave: ../x}\n"}
  args: [run, --config, c.yaml]
  refuse: ['security.enclave', '../x']
- name: plant secured by a keystore that is not there
  files: {<<: *farm, p.yaml: "layout: row.yaml\noutages: []\nsecurity: {keystore: keys}\n"}
  args: [plant, --config, p.yaml]
  refuse: ['security', 'not a keystore']
- name: security enabled by ROS 2 with no keystore
  files: {<<: *farm, c.yaml: "layout: row.yaml\n"}
  env: {ROS_SECURITY_ENABLE: "true"}
  args: [run, --config, c.yaml]
  refuse: ['ROS_SECURITY_KEYSTORE', 'not set']
- name: ROS_SECURITY_ENABLE neither true nor false
  files: {<<: *farm, c.yaml: "layout: row.yaml\n"}
  env: {ROS_SECURITY_ENABLE: "yes"}
  args: [run, --config, c.yaml]
  refuse: ['ROS_SECURITY_ENABLE', 'yes']
- name: ROS_SECURITY_STRATEGY neither Enforce nor Permissive
  files: {<<: *farm, c.yaml: "layout: row.yaml\nsecurity: {keystore: keys}\n"}
  env: {ROS_SECURITY_STRATEGY: "Strict"}
  args: [run, --config, c.yaml]
  refuse: ['ROS_SECURITY_STRATEGY', 'Strict']
- name: ROS_SECURITY_ENCLAVE_OVERRIDE outside the keystore
  files: {<<: *farm, c.yaml: "layout: row.yaml\nsecurity: {keystore: keys}\n"}
  env: {ROS_SECURITY_ENCLAVE_OVERRIDE: "/a/../../b"}
  args: [run, --config, c.yaml]
  refuse: ['ROS_SECURITY_ENCLAVE_OVERRIDE', '/a/../../b']
- name: a secured demo over seeds
  args: [demo, --secure, --seeds, "1"]
  refuse: ['--secure', '--seeds']
