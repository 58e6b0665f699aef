# expect-line: 7
# expect: module 'filter' (VisualFilter), self_index, 9
modules:
  sim: {class: EpuckSim, params: {robots: [[0, 0, 0], [0.5, 0, 0]]}}
  filter:
    class: VisualFilter
    params: {self_index: 9}
connections:
  - {from: sim.poses, to: filter.poses}
