# layout: PLayGen draws and regular grids of any size a user may ask for.
- name: cluster of 2000 turbines
  args: [layout, --style, cluster, --turbines, 2000, -o, l.yaml]
  refuse: ['turbines', '2000']
- name: grid of 2000 turbines
  args: [layout, --style, grid, --turbines, 2000, -o, l.yaml]
  refuse: ['turbines', '2000']
- name: parallel strings of 2000 turbines
  args: [layout, --style, parallel-string, --turbines, 2000, -o, l.yaml]
  refuse: ['turbines', '2000']
- name: multiple strings of 2000 turbines
  args: [layout, --style, multiple-string, --turbines, 2000, -o, l.yaml]
  refuse: ['turbines', '2000']
- name: a random style up to 100000 turbines
  args: [layout, --max-turbines, 100000, -o, l.yaml]
  refuse: ['max_turbines', '100000']
- name: zero turbines
  args: [layout, --style, grid, --turbines, 0, -o, l.yaml]
  refuse: ['turbines', '0']
- name: one turbine
  args: [layout, --style, cluster, --turbines, 1, -o, l.yaml]
  refuse: ['turbines', '1']
- name: min above max
  args: [layout, --min-turbines, 10, --max-turbines, 5, -o, l.yaml]
  refuse: ['min_turbines', 'max_turbines']
- name: spacing range reversed
  args: [layout, --spacing-range, 7, 2.5, -o, l.yaml]
  refuse: ['spacing']
- name: spacing of zero diameters
  args: [layout, --spacing-range, 0, 1, -o, l.yaml]
  refuse: ['spacing']
- name: NaN spacing
  args: [layout, --spacing-range, nan, 3, -o, l.yaml]
  refuse: ['spacing', 'NaN']
- name: plot into a missing directory
  args: [layout, --style, grid, --turbines, 9, -o, l.yaml, --plot, no/such/p.png]
  refuse: ['no/such/p.png']
- name: output into a missing directory
  args: [layout, --style, grid, --turbines, 9, -o, no/such/l.yaml]
  refuse: ['no/such/l.yaml']
- name: a turbine file with a NaN diameter
  files: {t.yaml: "name: T\ndiameter: .nan\nhub_height: 70\nws: [3, 10, 25]\npower: [0, 1000000, 2000000]\nct: [0.8, 0.8, 0.1]\n"}
  args: [layout, --style, grid, --turbines, 9, --turbine, t.yaml, -o, l.yaml]
  refuse: ['diameter']
- name: the largest cluster is drawn at once
  args: [layout, --style, cluster, --turbines, 300, -o, l.yaml]
  answer: 'cluster: 300 turbines'
- name: the largest parallel strings are refused after a bounded number of draws
  args: [layout, --style, parallel-string, --turbines, 300, -o, l.yaml]
  refuse: ['no parallel-string layout of 300 turbines', '500 draws']
- name: a spacing range past the acceptance limit
  args: [layout, --spacing-range, 1, 100, -o, l.yaml]
  refuse: ['spacing', '[1, 100]']
- name: an unknown style
  args: [layout, --style, spiral, -o, l.yaml]
  refuse: ["invalid value 'spiral'"]
- name: a missing turbine file
  args: [layout, --turbine, none.yaml, -o, l.yaml]
  refuse: ['none.yaml', 'No such file']
- name: output onto a directory
  files: {d/keep: ""}
  args: [layout, --style, grid, --turbines, 9, -o, d]
  refuse: ['d', 'is a folder']
- name: a NaN maximum extent
  args: [layout, --style, grid, --turbines, 9, --max-extent, nan, -o, l.yaml]
  refuse: ['max_extent', 'NaN']
- name: a negative maximum extent
  args: [layout, --style, grid, --turbines, 9, --max-extent, -5, -o, l.yaml]
  refuse: ['max_extent', '-5']
- name: a grid of 500 turbines beyond the default extent
  args: [layout, --style, grid, --turbines, 500, --spacing-range, 6.9, 7.1, -o, l.yaml]
  refuse: ['500 turbines', 'extent ≤ 150 D']
- name: a grid of 500 turbines within a wider extent
  args: [layout, --style, grid, --turbines, 500, --spacing-range, 6.9, 7.1, --max-extent, 400, -o, l.yaml]
  answer: '500 turbines'
