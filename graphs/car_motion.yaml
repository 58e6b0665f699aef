# Paper Fig. 1B: motion-based tracking of the same car: frame differencing -> clusters ->
# AttentiveTracker.  The annotated video: --set writer.path=out.mp4
description: car in the tunnel, motion-based localisation (paper Fig. 1B)
tick_duration: 0.04
ticks: 1500
modules:
  scene:             {class: TrackScene}
  motion_tracker:    {class: MotionTracker}
  attentive_tracker: {class: AttentiveTracker, params: {alpha: 0.9}}   # certainty halves in ~7 ticks
  writer:            {class: VideoWriter}
connections:
  - {from: scene.image, to: motion_tracker.image}
  - {from: motion_tracker.position, to: attentive_tracker.position}
  - {from: motion_tracker.certainty, to: attentive_tracker.certainty}
  - {from: scene.image, to: writer.image}
  - {from: attentive_tracker.prediction, to: writer.prediction}
  - {from: attentive_tracker.attention, to: writer.attention}
record:
  - scene.true_position
  - scene.occluded
  - scene.lap
  - motion_tracker.position
  - motion_tracker.certainty
  - attentive_tracker.*
