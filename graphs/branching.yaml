# Beyond the paper: a route that forks behind an occluder.  One guard drives the loop of
# graphs/multi_agent.yaml; behind the wall it keeps along y = 0.8 (its path) or, with
# probability branch_probability, turns down to y = 0.62 (its branch), drawn from the
# simulator's rng each lap.  Both reappear in the left opening, at different places.  One
# scout with an all-round field (so where it looks does not matter) learns the two outcomes
# of the disappearance at the middle opening and their probabilities.
#   ikaros-py run graphs/branching.yaml --record runs/branching
# A second robot is parked in the top right corner, out of sight (the scouts watch two targets).
description: a guard whose route forks behind the wall (p = 0.3 for the branch)
tick_duration: 0.1
ticks: 10000                   # twenty-one laps: twenty passages after the first
params:
  obstacles: [[-1.0, 0.40, -0.6, 0.50], [-0.4, 0.40, -0.1, 0.50], [0.1, 0.40, 0.4, 0.50],
              [0.6, 0.40, 1.0, 0.50], [-0.45, -0.12, -0.30, 0.0], [0.30, -0.12, 0.45, 0.0]]
modules:
  sim:
    class: EpuckSim
    params:
      robots: [[0, 0, 0], [0.95, 0.95, 0.0], [0.0, -0.3, 1.5708]]
      paths: [[[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]], [], []]
      branches: [[[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.2, 0.8], [-0.2, 0.62], [-0.8, 0.62]], [], []]
      branch_probability: [0.3]
      start: [0.0]
      wheel_noise: 0.2
      speed: 0.1
      obstacles: []            # visual occluders only: the guard drives through the wall's ends (as in multi_agent.yaml)
  visual_filter:     {class: VisualFilter, params: {self_index: 2, targets: [0, 1], fov: 360, robots_occlude: false}}
  attentive_tracker:
    class: AttentiveTracker
    params: {matching_radius: 0.15, alpha: 0.97, fallback: last_seen, center: [0.0, 0.0]}
  error:             {class: PredictionError, params: {targets: [0, 1]}}
connections:
  - {from: sim.poses, to: visual_filter.poses}
  - {from: visual_filter.positions, to: attentive_tracker.positions}
  - {from: visual_filter.certainties, to: attentive_tracker.certainties}
  - {from: attentive_tracker.prediction, to: error.prediction}
  - {from: sim.positions, to: error.truth}
record:
  - sim.positions
  - sim.laps
  - attentive_tracker.prediction
  - attentive_tracker.expected_appearance
  - attentive_tracker.visible
  - error.error
