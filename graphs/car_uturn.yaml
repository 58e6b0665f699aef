# A tunnel that hides a U-turn: the car enters going right and leaves going left, 100 px
# above where it went in.  Three trackers watch the same colour localisation side by side:
# the event-predicting AttentiveTracker, a constant-velocity Kalman filter, hold-last-position.
#   ikaros-py run graphs/car_uturn.yaml --record runs/uturn && ikaros-py plot trackers runs/uturn
description: U-turn in a tunnel; AttentiveTracker vs KalmanTracker vs LastSeenTracker
tick_duration: 0.04
ticks: 1300                    # five laps of 259 ticks
modules:
  scene:
    class: TrackScene
    params:
      # a loop: right along y=330, a flat U-turn (half an ellipse, 25 px deep, 100 px across)
      # at x=480-505, left along y=230, a round U-turn at the left end (image frame, pixels)
      track: [[100, 330], [480, 330], [487.7, 327.6], [494.7, 320.5], [500.2, 309.4], [503.8, 295.5],
              [505, 280], [503.8, 264.5], [500.2, 250.6], [494.7, 239.5], [487.7, 232.4], [480, 230],
              [100, 230], [84.5, 232.4], [70.6, 239.5], [59.5, 250.6], [52.4, 264.5], [50, 280],
              [52.4, 295.5], [59.5, 309.4], [70.6, 320.5], [84.5, 327.6]]
      tunnels: [[0.3567, 0.4923]]          # from x=470 on the bottom strand round to x=470 on the top
      speed: 4.0
  color_tracker:     {class: ColorTracker, params: {target_rgb: [220, 30, 30]}}
  attentive_tracker: {class: AttentiveTracker, params: {alpha: 0.9, center: [320, 280]}}
  kalman_tracker:    {class: KalmanTracker, params: {alpha: 0.9, center: [320, 280]}}
  last_seen_tracker: {class: LastSeenTracker, params: {alpha: 0.9, center: [320, 280]}}
connections:
  - {from: scene.image, to: color_tracker.image}
  - {from: color_tracker.position, to: attentive_tracker.position}
  - {from: color_tracker.certainty, to: attentive_tracker.certainty}
  - {from: color_tracker.position, to: kalman_tracker.position}
  - {from: color_tracker.certainty, to: kalman_tracker.certainty}
  - {from: color_tracker.position, to: last_seen_tracker.position}
  - {from: color_tracker.certainty, to: last_seen_tracker.certainty}
record:
  - scene.true_position
  - scene.occluded
  - scene.lap
  - color_tracker.*tion
  - color_tracker.certainty
  - "*_tracker.prediction"
  - "*_tracker.certainty"
  - "*_tracker.attention"
