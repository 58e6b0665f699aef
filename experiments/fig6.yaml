# Paper Fig. 6: per-lap prediction error of the four scouts at their different places.
#   ikaros-py sweep experiments/fig6.yaml --plot fig6.png
description: Fig. 6 - scout placement (one run; each scout is a line)
graph: ../graphs/multi_agent.yaml
variants:
  default: {}
figure: fig6
