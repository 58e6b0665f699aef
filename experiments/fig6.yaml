# Paper Fig. 6: per-lap prediction error of the four scouts at their different places.
#   ikaros-py sweep experiments/fig6.yaml --plot fig6.png
description: Fig. 6 - scout placement (each scout is a line; mean over seeds with a band)
graph: ../graphs/multi_agent.yaml
seeds: 10                  # the guards' starting phases and wheel noise differ per seed: mean ± sd over 10
variants:
  default: {}
figure: fig6
