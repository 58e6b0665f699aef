# expect-line: 6
# expect: module 'sim' (EpuckSim), parameter 'paths'
modules:
  sim:
    class: EpuckSim
    params: {robots: [[0, 0, 0]], paths: [[[0, 0]]]}
