# Beyond the paper (issue 22, 5b; its future work: "the attention system could override the
# navigation system if the robot has to move to be able to perceive the attention area"): the
# system of multi_agent.yaml (paper Figs 4-5), the same arena, guards, scouts and pooling, with a
# VantagePoint per scout (vantage1-vantage4).  For two laps (settle_ticks) each remembers where its
# tracker put the guards (seen, or predicted while hidden); then it picks the point within
# max_travel (0.4 m) of its start from which most of those places are in line of sight, off the
# guards' route, and the scout drives there (EpuckSim.goals; its visual field and head follow it).
# --set move=false keeps every scout still (the VantagePoints still report their choice in `best`).
#   ikaros-py run graphs/moving_scouts.yaml --record runs/moving && ikaros-py plot fig6 runs/moving
#   ikaros-py sweep experiments/moving.yaml          # still against moving, 10 seeds
# World frame: metres, x right, y up, arena [-1, 1] x [-1, 1]; angles in radians.
description: the four scouts of multi_agent.yaml, each driving to a vantage point it learns
tick_duration: 0.1             # seconds per tick
ticks: 4700                    # ten complete laps of the guards (4.6 m at 0.1 m/s, and some slack:
                               # wheel noise and waiting make the laps a little longer)
params:
  move: true                   # the scouts drive to their vantage points (false: they stay still);
                               # inherited by every VantagePoint
  # axis-aligned rectangles [xmin, ymin, xmax, ymax]; inherited by every VisualFilter.
  # The wall at y 0.40-0.50 has openings 0.2 m wide centred on x = -0.5, 0, 0.5.
  obstacles: [[-1.0, 0.40, -0.6, 0.50], [-0.4, 0.40, -0.1, 0.50], [0.1, 0.40, 0.4, 0.50],
              [0.6, 0.40, 1.0, 0.50], [-0.45, -0.12, -0.30, 0.0], [0.30, -0.12, 0.45, 0.0]]
modules:
  sim:
    class: EpuckSim
    params:
      robots: [[0, 0, 0], [0, 0, 0],                       # guards: placed on their path
               [0.0, -0.3, 1.5708], [0.3, -0.5, 1.5708],   # scouts 1-4
               [0.55, -0.7, 1.5708], [0.8, -0.9, 1.5708]]
      paths: [[[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]],
              [[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]], [], [], [], []]
      start: [0.0, 0.5]        # lap fractions; the seed moves them (below)
      # What a real experiment does not control, drawn from the seed (--seed K): where on the
      # loop both guards are when the scouts start (anywhere), their relative phase (0.5 +- 0.1
      # of a lap) and wheel-speed noise (rad/s per wheel and tick; cruise is ~4.9 rad/s).
      # The paper's one fixed condition: --set sim.start_shift=0 --set sim.start_jitter=0
      # --set sim.wheel_noise=0.
      start_shift: 1.0
      start_jitter: 0.1
      wheel_noise: 0.2
      speed: 0.1
      # The obstacles are visual occluders (the paper's "visual obstacles"): the guards drive
      # behind them, and at x = +-0.8 through the wall's ends, so they are not solid here.
      # Robots still never overlap each other (body_radius 0.037 m).
      obstacles: []
  scout1: {graph: scout.yaml, params: {index: 2}}
  scout2: {graph: scout.yaml, params: {index: 3}}
  scout3: {graph: scout.yaml, params: {index: 4}}
  scout4: {graph: scout.yaml, params: {index: 5}}
  # scout k is row k + 1 of the simulator; obstacles and move are inherited from the graph
  vantage:      {class: VantagePoint, count: 4, params: {self_index: "${i + 1}", targets: [0, 1]}}
  fusion:       {class: CooperativeFusion}
  fusion_error: {class: PredictionError, params: {targets: [0, 1]}}
connections:
  - {from: sim.poses, to: scout1.visual_filter.poses}
  - {from: sim.poses, to: scout1.epistemic_action.poses}
  - {from: sim.positions, to: scout1.error.truth}
  - {from: sim.poses, to: scout2.visual_filter.poses}
  - {from: sim.poses, to: scout2.epistemic_action.poses}
  - {from: sim.positions, to: scout2.error.truth}
  - {from: sim.poses, to: scout3.visual_filter.poses}
  - {from: sim.poses, to: scout3.epistemic_action.poses}
  - {from: sim.positions, to: scout3.error.truth}
  - {from: sim.poses, to: scout4.visual_filter.poses}
  - {from: sim.poses, to: scout4.epistemic_action.poses}
  - {from: sim.positions, to: scout4.error.truth}
  - {from: scout1.attentive_tracker.prediction, to: fusion.predictions}
  - {from: scout2.attentive_tracker.prediction, to: fusion.predictions}
  - {from: scout3.attentive_tracker.prediction, to: fusion.predictions}
  - {from: scout4.attentive_tracker.prediction, to: fusion.predictions}
  - {from: scout1.attentive_tracker.certainty, to: fusion.certainties}
  - {from: scout2.attentive_tracker.certainty, to: fusion.certainties}
  - {from: scout3.attentive_tracker.certainty, to: fusion.certainties}
  - {from: scout4.attentive_tracker.certainty, to: fusion.certainties}
  - {from: scout1.attentive_tracker.visible, to: fusion.visible}      # sightings, for the reliability weights
  - {from: scout2.attentive_tracker.visible, to: fusion.visible}
  - {from: scout3.attentive_tracker.visible, to: fusion.visible}
  - {from: scout4.attentive_tracker.visible, to: fusion.visible}
  - {from: sim.poses, to: "vantage*.poses"}
  - {from: scout1.attentive_tracker.prediction, to: vantage1.prediction}
  - {from: scout1.attentive_tracker.visible, to: vantage1.visible}
  - {from: scout2.attentive_tracker.prediction, to: vantage2.prediction}
  - {from: scout2.attentive_tracker.visible, to: vantage2.visible}
  - {from: scout3.attentive_tracker.prediction, to: vantage3.prediction}
  - {from: scout3.attentive_tracker.visible, to: vantage3.visible}
  - {from: scout4.attentive_tracker.prediction, to: vantage4.prediction}
  - {from: scout4.attentive_tracker.visible, to: vantage4.visible}
  # each goal into its scout's row of the simulator (rows 0-1, the guards, follow their paths)
  - {from: vantage1.goal, to: "sim.goals[2][0:2]", delay: 1}
  - {from: vantage2.goal, to: "sim.goals[3][0:2]", delay: 1}
  - {from: vantage3.goal, to: "sim.goals[4][0:2]", delay: 1}
  - {from: vantage4.goal, to: "sim.goals[5][0:2]", delay: 1}
  - {from: fusion.prediction, to: fusion_error.prediction}
  - {from: sim.positions, to: fusion_error.truth}
record:
  - sim.poses                  # [x, y, heading]: the live page's arena draws the bodies from it
  - sim.positions
  - sim.laps
  - "scout*.error.error"
  - "scout*.attentive_tracker.prediction"
  - "scout*.attentive_tracker.certainty"
  - "scout*.visual_filter.certainties"
  - "scout*.visual_filter.field"
  - "scout*.head.direction"
  - "scout*.epistemic_action.mode"
  - fusion.prediction
  - fusion.certainty
  - fusion_error.error
  - "vantage*.best"
  - "vantage*.gain"
  - "vantage*.goal"
# The live page (ikaros-py run graphs/multi_agent.yaml --serve): Fig. 5 live and the errors of Fig. 6.
views:
  # colours: one per scout group (and per top-level module), the same in every widget and the
  # page's diagram; fusion takes the green its pooled prediction is drawn in
  - type: arena
    title: "Fig. 5: guards (red), each scout in its colour with its visual field and predictions (x), pooled (o)"
    bounds: [-1, -1, 1, 1]
    layers:
      - {kind: rects, param: obstacles, color: "#555"}
      - {kind: polylines, param: sim.paths, closed: true, color: "#e8a0a0"}
      - {kind: polygons, output: "scout*.visual_filter.field", label: visual field}
      - {kind: bodies, output: sim.poses, radius: 0.037,
         color: ["#d62728", "#d62728", "#1f77b4", "#1f77b4", "#1f77b4", "#1f77b4"],
         labels: [guard 0, guard 1, scout1, scout2, scout3, scout4]}
      - {kind: points, output: "scout*.attentive_tracker.prediction", marker: cross, label: "scout's prediction"}
      - {kind: points, output: fusion.prediction, marker: circle, color: "#2ca02c", label: pooled prediction}
  - {type: plot, title: "prediction error, m (Fig. 6)", window: 60, labels: [guard 0, guard 1],
     signals: ["scout*.error.error", fusion_error.error]}
  - {type: plot, title: "certainty", window: 60, labels: [guard 0, guard 1],
     signals: ["scout*.attentive_tracker.certainty", fusion.certainty]}
  - {type: raster, title: "guard in sight", window: 60, labels: [guard 0, guard 1],
     signals: ["scout*.attentive_tracker.visible"]}
  - {type: polar, title: "head directions, rad", signals: ["scout*.head.direction"]}
  - {type: heatmap, title: "fusion weights (rows: scouts, columns: guards)", signal: fusion.weights, vmin: 0, vmax: 1}
  - {type: table, title: scouts, signals: ["scout*.epistemic_action.mode", "scout*.head.direction", sim.laps]}
