# datagen and dataset: settings of a dataset run, and damaged or clashing datasets.
- name: zero scenarios
  args: [datagen, --kind, standard, --scenarios, 0, -o, d]
  refuse: ['scenarios', '0 is outside 1..=']
- name: zero scenarios per file
  args: [datagen, --kind, standard, --scenarios, 10, --scenarios-per-file, 0, -o, d]
  refuse: ['scenarios_per_file', '0 is outside 1..=']
- name: more samples per scenario than the GA evaluates
  args: [datagen, --kind, enhanced, --scenarios, 2, --population, 4, --generations, 2, --samples-per-scenario, 1000, -o, d]
  refuse: ['samples_per_scenario', '1000']
- name: over an existing dataset
  copy: [dataset]
  args: [datagen, --kind, standard, --scenarios, 4, --max-turbines, 4, -o, dataset]
  refuse: ['dataset', '--force']
- name: wind speed range reversed
  args: [datagen, --kind, standard, --scenarios, 4, --ws-range, 15, 8, -o, d]
  refuse: ['ws']
- name: wind speed range beyond the curve
  args: [datagen, --kind, standard, --scenarios, 4, --ws-range, 0, 100, -o, d]
  refuse: ['ws', 'power curve']
- name: TI range from zero
  args: [datagen, --kind, standard, --scenarios, 4, --ti-range, 0, 0.1, -o, d]
  refuse: ['ti']
- name: one-turbine farms
  args: [datagen, --kind, standard, --scenarios, 4, --min-turbines, 1, -o, d]
  refuse: ['min_turbines']
- name: farms of 100000 turbines
  args: [datagen, --kind, standard, --scenarios, 4, --max-turbines, 100000, -o, d]
  refuse: ['max_turbines', '100000']
- name: shard index past the count
  args: [datagen, --kind, standard, --scenarios, 4, --shard, 2/2, -o, d]
  refuse: ['shard']
- name: shard count zero
  args: [datagen, --kind, standard, --scenarios, 4, --shard, 0/0, -o, d]
  refuse: ['shard']
- name: GA population zero
  args: [datagen, --kind, enhanced, --scenarios, 2, --population, 0, -o, d]
  refuse: ['population']
- name: zero threads
  args: [datagen, --kind, standard, --scenarios, 4, --threads, 0, -o, d]
  refuse: ['threads']
- name: a surrogate GA for the standard kind
  args: [datagen, --kind, standard, --scenarios, 4, --ga-backend, surrogate, -o, d]
  refuse: ['ga']
- name: spacing below PLayGen's
  args: [datagen, --kind, standard, --scenarios, 4, --spacing-range, 0.5, 1, -o, d]
  refuse: ['spacing']
- name: output under a file
  files: {f: "x"}
  args: [datagen, --kind, standard, --scenarios, 4, -o, f/d]
  refuse: ['f/d']
- name: a billion billion scenarios
  args: [datagen, --kind, standard, --scenarios, 1000000000000000000, -o, d]
  refuse: ['scenarios', '1000000000000000000']
- name: verify a missing directory
  args: [dataset, verify, nothing]
  refuse: ['nothing']
- name: verify a NaN power label
  copy: [dataset]
  damage: nan_label
  args: [dataset, verify, dataset]
  refuse: ['power', 'sample', 'not finite']
- name: verify a manifest field of the wrong type
  copy: [dataset]
  damage: manifest_type
  args: [dataset, verify, dataset]
  refuse: ['manifest.json', 'scenarios', 'line']
- name: verify a truncated part file
  copy: [dataset]
  files: {dataset/part-00000.safetensors: "short"}
  args: [dataset, verify, dataset]
  refuse: ['part-00000.safetensors']
- name: merge into an existing dataset
  copy: [dataset]
  args: [dataset, merge, -o, dataset, '{fixture:dataset}']
  refuse: ['dataset', '--force']
- name: merge a damaged input
  copy: [dataset]
  damage: nan_label
  args: [dataset, merge, -o, merged, dataset]
  refuse: ['power', 'not finite']
- name: merge a directory with no manifest
  files: {empty/readme: "not a dataset"}
  args: [dataset, merge, -o, merged, empty]
  refuse: ['empty', 'manifest.json']
- name: a TI range past 1
  args: [datagen, --kind, standard, --scenarios, 4, --ti-range, 0.1, 2, -o, d]
  refuse: ['ti', '2']
- name: a NaN wind-speed bound
  args: [datagen, --kind, standard, --scenarios, 4, --ws-range, nan, 10, -o, d]
  refuse: ['ws', 'NaN']
- name: a GA population beyond the maximum
  args: [datagen, --kind, enhanced, --scenarios, 2, --population, 100000, -o, d]
  refuse: ['population', '100000']
- name: a million GA generations
  args: [datagen, --kind, enhanced, --scenarios, 2, --generations, 1000000, -o, d]
  refuse: ['generations', '1000000']
- name: no kind
  args: [datagen, --scenarios, 4, -o, d]
  refuse: ['--kind']
- name: a surrogate GA without a usable model
  args: [datagen, --kind, enhanced, --scenarios, 2, --ga-backend, surrogate, --model, nomodel, -o, d]
  refuse: ['nomodel']
- name: a force that would replace what is not a dataset
  files: {d/notes.txt: "mine"}
  args: [datagen, --kind, standard, --scenarios, 4, --max-turbines, 4, -o, d, --force]
  refuse: ['d', 'not empty']
- name: a forced replacement of a dataset
  copy: [dataset]
  args: [datagen, --kind, standard, --scenarios, 4, --max-turbines, 4, -o, dataset, --force]
  answer: 'standard dataset: 4 scenarios'
