# Paper Fig. 9: the four scouts' predictions of guard 0 and their certainty-weighted combination.
#   ikaros-py sweep experiments/fig9.yaml --plot fig9.png
description: Fig. 9 - cooperating scouts
graph: ../graphs/multi_agent.yaml
variants:
  default: {}
figure: fig9
