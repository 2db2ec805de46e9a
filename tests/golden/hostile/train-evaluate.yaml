# train and evaluate: settings, damaged datasets and damaged models.
- name: zero steps
  args: [train, --data, '{fixture:dataset}', --steps, 0, -o, m]
  refuse: ['steps', '0']
- name: a NaN power label
  copy: [dataset]
  damage: nan_label
  args: [train, --data, dataset, --steps, 2, -o, m]
  refuse: ['power', 'sample', 'not finite']
- name: learning rate 1e30
  args: [train, --data, '{fixture:dataset}', --steps, 2, --lr, 1e30, -o, m]
  refuse: ['lr', '(0, 1]']
- name: learning rate zero
  args: [train, --data, '{fixture:dataset}', --steps, 2, --lr, 0, -o, m]
  refuse: ['lr', '0']
- name: NaN learning rate
  args: [train, --data, '{fixture:dataset}', --steps, 2, --lr, nan, -o, m]
  refuse: ['lr', 'NaN']
- name: batch zero
  args: [train, --data, '{fixture:dataset}', --steps, 2, --batch, 0, -o, m]
  refuse: ['batch', '0']
- name: validate every zero steps
  args: [train, --data, '{fixture:dataset}', --steps, 2, --validate-every, 0, -o, m]
  refuse: ['validate_every', '0']
- name: negative farm loss weight
  args: [train, --data, '{fixture:dataset}', --steps, 2, --farm-loss-weight, -1, -o, m]
  refuse: ['farm_loss_weight', '-1']
- name: an unknown preset
  args: [train, --data, '{fixture:dataset}', --steps, 2, --preset, huge, -o, m]
  refuse: ['preset', 'huge']
- name: a missing dataset
  args: [train, --data, nothing, --steps, 2, -o, m]
  refuse: ['nothing']
- name: a missing init model
  args: [train, --data, '{fixture:dataset}', --steps, 2, --init, nomodel, -o, m]
  refuse: ['nomodel']
- name: init from a NaN model
  copy: [model]
  damage: nan_weights
  args: [train, --data, '{fixture:dataset}', --steps, 2, --init, model, -o, m]
  refuse: ['model.safetensors', 'not finite']
- name: output onto a file
  files: {m: "x"}
  args: [train, --data, '{fixture:dataset}', --steps, 2, -o, m]
  refuse: ['m']
- name: a billion steps of warm-up
  args: [train, --data, '{fixture:dataset}', --steps, 2, --warmup, 1000000000, -o, m]
  refuse: ['warmup', '1000000000 is outside 0..=100000000']
- name: evaluate a NaN model
  copy: [model]
  damage: nan_weights
  args: [evaluate, --model, model, --data, '{fixture:dataset}', --plots, ev]
  refuse: ['model.safetensors', 'not finite']
- name: evaluate a 1e30 model
  copy: [model]
  damage: huge_weights
  args: [evaluate, --model, model, --data, '{fixture:dataset}', --plots, ev]
  refuse: ['reference case']
- name: evaluate a missing model
  args: [evaluate, --model, nomodel, --data, '{fixture:dataset}', --plots, ev]
  refuse: ['nomodel']
- name: evaluate on a missing dataset
  args: [evaluate, --model, '{root}/models/wakesteer-cpu', --data, nothing, --plots, ev]
  refuse: ['nothing']
- name: evaluate on a NaN label
  copy: [dataset]
  damage: nan_label
  args: [evaluate, --model, '{root}/models/wakesteer-cpu', --data, dataset, --plots, ev]
  refuse: ['power', 'not finite']
- name: evaluate with a GA of zero
  args: [evaluate, --model, '{root}/models/wakesteer-cpu', --data, '{fixture:dataset}', --plots, ev, --yaw-population, 0]
  refuse: ['yaw_population']
- name: evaluate plots under a file
  files: {f: "x"}
  args: [evaluate, --model, '{root}/models/wakesteer-cpu', --data, '{fixture:dataset}', --plots, f/ev]
  refuse: ['f/ev']
- name: a batch of a billion
  args: [train, --data, '{fixture:dataset}', --steps, 2, --batch, 1000000000, -o, m]
  refuse: ['batch', '1000000000']
- name: a billion steps
  args: [train, --data, '{fixture:dataset}', --steps, 1000000000, -o, m]
  refuse: ['steps', '1000000000']
- name: grow without init
  args: [train, --data, '{fixture:dataset}', --steps, 2, --grow, -o, m]
  refuse: ['--init']
- name: a CUDA device on a build without it
  args: [train, --data, '{fixture:dataset}', --steps, 2, --device, cuda, -o, m]
  refuse: ['device', 'CUDA']
- name: init from a model with a damaged config
  copy: [model]
  files: {model/config.json: '{"model": 5}'}
  args: [train, --data, '{fixture:dataset}', --steps, 2, --init, model, -o, m]
  refuse: ['config.json']
- name: evaluate with ten million GA generations
  args: [evaluate, --model, '{root}/models/wakesteer-cpu', --data, '{fixture:dataset}', --plots, ev, --yaw-generations, 10000000]
  refuse: ['yaw_generations', '10000000']
- name: evaluate a NaN residual model
  copy: [residual]
  damage: nan_weights
  args: [evaluate, --model, residual, --data, '{fixture:dataset}', --plots, ev]
  refuse: ['model.safetensors', 'not finite']
- name: optimise on a 1e30 residual model
  copy: [residual]
  damage: huge_weights
  args: [optimise, --layout, '{root}/config/layouts/hornsrev1.yaml', --ws, 8, --wd, 270, --ti, 0.06, --backend, surrogate, --model, residual, --generations, 2]
  refuse: ['reference case']
