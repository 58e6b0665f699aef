# A swarm: `scouts` scouts (default 40) on a grid below the wall learn to predict `guards`
# guards (default 2) that share the paper's loop at even phases (guard k starts at lap
# fraction (k - 1) / guards).  The arena, the scouts' groups and the pooling are those of
# multi_agent.yaml (paper Figs 4-6, 9); only the numbers change:
#   ikaros-py run graphs/swarm.yaml --set scouts=8 --set guards=4 --record runs/swarm
# Rows of the simulator: guards 0 .. guards-1, then the scouts (scout k is row guards + k - 1).
# Scout k stands at column (k - 1) % columns, row (k - 1) // columns of a grid with its
# top-left at (grid_x, grid_y), spacing grid_step, all looking up (+y).
# World frame: metres, x right, y up, arena [-1, 1] x [-1, 1]; angles in radians.
description: N scouts on a grid learning to predict M guards on the paper's loop
tick_duration: 0.1             # seconds per tick
ticks: 4700                    # ten complete laps of the guards (4.6 m at 0.1 m/s, and some slack:
                               # wheel noise and waiting make the laps a little longer)
params:
  scouts: 40                   # number of scouts
  guards: 2                    # number of guards on the loop
  columns: 10                  # scouts per grid row
  grid_x: -0.9                 # the grid's first scout, m (below the pillars, y < -0.12 - body)
  grid_y: -0.25
  grid_step: 0.2               # m between neighbouring scouts
  obstacles: [[-1.0, 0.40, -0.6, 0.50], [-0.4, 0.40, -0.1, 0.50], [0.1, 0.40, 0.4, 0.50],
              [0.6, 0.40, 1.0, 0.50], [-0.45, -0.12, -0.30, 0.0], [0.30, -0.12, 0.45, 0.0]]
modules:
  sim:
    class: EpuckSim
    params:
      robots:
        - {count: "${guards}", item: [0, 0, 0]}                # placed on their path
        - count: "${scouts}"
          item: ["${grid_x + grid_step * ((i - 1) % columns)}", "${grid_y - grid_step * ((i - 1) // columns)}",
                 1.5708]
      paths:
        - {count: "${guards}", item: [[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]]}
      start: [{count: "${guards}", item: "${(i - 1) / guards}"}]
      speed: 0.1
      obstacles: []            # visual occluders only (see multi_agent.yaml)
  scout:
    graph: scout.yaml
    count: "${scouts}"         # scout1 .. scoutN
    params: {index: "${guards + i - 1}", targets: [{count: "${guards}", item: "${i - 1}"}]}
  fusion:       {class: CooperativeFusion}
  fusion_error: {class: PredictionError, params: {targets: [{count: "${guards}", item: "${i - 1}"}]}}
connections:
  - {from: sim.poses, to: "scout*.visual_filter.poses"}
  - {from: sim.poses, to: "scout*.epistemic_action.poses"}
  - {from: sim.positions, to: "scout*.error.truth"}
  - {from: "scout*.attentive_tracker.prediction", to: fusion.predictions}
  - {from: "scout*.attentive_tracker.certainty", to: fusion.certainties}
  - {from: "scout*.attentive_tracker.visible", to: fusion.visible}      # sightings: the reliability weights
  - {from: fusion.prediction, to: fusion_error.prediction}
  - {from: sim.positions, to: fusion_error.truth}
record:
  - sim.positions
  - sim.laps
  - "scout*.error.error"
  - fusion.prediction
  - fusion_error.error
