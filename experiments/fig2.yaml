# Paper Fig. 2: the car in the tunnel, with the predicted path, the prediction and the attended place.
#   ikaros-py sweep experiments/fig2.yaml --plot fig2.png
description: Fig. 2 - the annotated frame (re-rendered from the recording)
graph: ../graphs/car_color.yaml
ticks: 700
variants:
  default: {}
figure: fig2
