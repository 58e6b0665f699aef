# Paper Fig. 7: the width of scout 1's visual field, from a camera-like 30 degrees to all around.
#   ikaros-py sweep experiments/fig7.yaml --plot fig7.png
description: Fig. 7 - width of the visual field of scout 1
graph: ../graphs/multi_agent.yaml
seeds: 10                  # the guards' starting phases and wheel noise differ per seed: mean ± sd over 10
grid:
  scout1.visual_filter.fov: [30, 60, 120, 180, 360]
figure: fig7
