# Paper Fig. 1B on real footage: a video file -> motion-based localisation -> AttentiveTracker.
#   ikaros-py run graphs/car_video.yaml --set video.path=my_video.mp4 --record runs/video
# The run ends at the end of the file; there is no ground truth, so record what the trackers say.
description: a video file through motion-based tracking and the AttentiveTracker (paper Fig. 1B)
tick_duration: 0.04
modules:
  video:             {class: VideoSource}         # path from the command line: --set video.path=...
  motion_tracker:    {class: MotionTracker}
  attentive_tracker: {class: AttentiveTracker, params: {alpha: 0.9}}   # certainty halves in ~7 ticks
  writer:            {class: VideoWriter}
connections:
  - {from: video.image, to: motion_tracker.image}
  - {from: motion_tracker.position, to: attentive_tracker.position}
  - {from: motion_tracker.certainty, to: attentive_tracker.certainty}
  - {from: video.image, to: writer.image}
  - {from: attentive_tracker.prediction, to: writer.prediction}
  - {from: attentive_tracker.attention, to: writer.attention}
record:
  - video.frame
  - motion_tracker.position
  - motion_tracker.certainty
  - attentive_tracker.*
