# A tunnel hiding a U-turn: AttentiveTracker against a Kalman filter and hold-last-position.
#   ikaros-py sweep experiments/uturn.yaml --plot uturn.png
description: U-turn in the tunnel - tracker comparison
graph: ../graphs/car_uturn.yaml
variants:
  default: {}
figure: trackers
