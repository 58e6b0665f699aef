# Paper Fig. 3: the car graph over three laps; the four panels and their numbers.
#   ikaros-py sweep experiments/fig3.yaml --plot fig3.png
description: Fig. 3 - colour-based car tracking through a tunnel
graph: ../graphs/car_color.yaml
ticks: 1040
variants:
  default: {}
figure: fig3
