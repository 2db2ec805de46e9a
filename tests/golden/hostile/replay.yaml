# replay: recordings that are missing, damaged, repeated or empty, and bad output paths.
# The fixture recording is a minute's dry run of the shipped configuration.
- name: the same recording twice
  args: [replay, '{fixture:recording}/dry_run_000.mcap', '{fixture:recording}/dry_run_000.mcap', --bound-evaluations, 0]
  refuse: ['dry_run_000.mcap', 'more than once']
- name: a recording with no messages
  copy: [recording]
  damage: empty_recording
  args: [replay, recording/dry_run_000.mcap, --bound-evaluations, 0]
  refuse: ['dry_run_000.mcap']
- name: a bit-flipped recording
  copy: [recording]
  damage: bitflip
  args: [replay, recording/dry_run_000.mcap, --bound-evaluations, 0]
  refuse: ['dry_run_000.mcap', 'damaged']
- name: a missing recording
  args: [replay, none.mcap]
  refuse: ['none.mcap', 'No such file']
- name: a file that is not MCAP
  files: {x.mcap: "this is not a recording\n"}
  args: [replay, x.mcap]
  refuse: ['x.mcap', 'MCAP']
- name: JSON report into a missing directory
  args: [replay, '{fixture:recording}/dry_run_000.mcap', --bound-evaluations, 0, --json, no/such/r.json]
  refuse: ['no/such/r.json']
- name: JSON report onto a directory
  files: {d/keep: ""}
  args: [replay, '{fixture:recording}/dry_run_000.mcap', --bound-evaluations, 0, --json, d]
  refuse: ['d']
- name: plot into a missing directory
  args: [replay, '{fixture:recording}/dry_run_000.mcap', --bound-evaluations, 0, --plot, no/such/p.png]
  refuse: ['no/such/p.png']
- name: an upper bound of 1e18 evaluations
  args: [replay, '{fixture:recording}/dry_run_000.mcap', --bound-evaluations, 1000000000000000000]
  refuse: ['bound_evaluations', '1000000000000000000']
- name: a directory for a recording
  files: {d/keep: ""}
  args: [replay, d]
  refuse: ['d']
- name: a negative bound
  args: [replay, '{fixture:recording}/dry_run_000.mcap', --bound-evaluations, -5]
  refuse: ["invalid value '-5'"]
- name: a cut recording replays as far as it goes
  copy: [recording]
  damage: cut
  args: [replay, recording/dry_run_000.mcap, --bound-evaluations, 0]
  answer: 'decisions reproduced'
- name: a recording with its session but no messages
  copy: [recording]
  damage: no_messages
  args: [replay, recording/dry_run_000.mcap, --bound-evaluations, 0]
  refuse: ['dry_run_000.mcap', 'nothing to replay']
