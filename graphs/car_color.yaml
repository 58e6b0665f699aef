# Paper Fig. 1A: colour-based tracking of a toy car that disappears in a tunnel.
# A rendered camera view -> rgI colour localisation -> the event-predicting AttentiveTracker.
# The annotated video of Fig. 2: --set writer.path=out.mp4
description: car in the tunnel, colour-based localisation (paper Figs 1A, 2, 3)
tick_duration: 0.04            # 25 frames per second
ticks: 1500                    # about three laps of the default track
modules:
  scene:             {class: TrackScene}
  color_tracker:     {class: ColorTracker, params: {target_rgb: [220, 30, 30]}}
  attentive_tracker: {class: AttentiveTracker, params: {alpha: 0.9}}   # certainty halves in ~7 ticks
  writer:            {class: VideoWriter}        # writes only when writer.path is set
connections:
  - {from: scene.image, to: color_tracker.image}
  - {from: color_tracker.position, to: attentive_tracker.position}
  - {from: color_tracker.certainty, to: attentive_tracker.certainty}
  - {from: scene.image, to: writer.image}
  - {from: attentive_tracker.prediction, to: writer.prediction}
  - {from: attentive_tracker.attention, to: writer.attention}
record:
  - scene.true_position
  - scene.occluded
  - scene.lap
  - color_tracker.position
  - color_tracker.certainty
  - attentive_tracker.*
# The live page (ikaros-py run graphs/car_color.yaml --serve): Fig. 2 and the Fig. 3 signals.
views:
  - type: image
    title: "Fig. 2: camera, localisation (dot), prediction (cross), attention (circle)"
    image: scene.image
    overlays:
      - {output: color_tracker.position, marker: dot, color: "#ffe14d", label: located}
      - {output: attentive_tracker.prediction, marker: cross, color: "#00e5ff", label: prediction}
      - {output: attentive_tracker.attention, marker: circle, color: "#ff4dff", label: attention}
  - {type: plot, title: "certainty (Fig. 3A, B)", signals: [color_tracker.certainty, attentive_tracker.certainty]}
  - {type: plot, title: "horizontal position, px (Fig. 3C, D)", component: 0,
     signals: [scene.true_position, attentive_tracker.prediction, attentive_tracker.attention]}
  - {type: table, title: tracker, signals: ["attentive_tracker.*", scene.occluded, scene.lap]}
