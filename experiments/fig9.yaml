# Paper Fig. 9: the four scouts' predictions of guard 0 and their pooled prediction, pooled three
# ways: by reliability (CooperativeFusion's default: certainty and each scout's past error against
# other scouts' sightings), the certainty-weighted mean (the paper's wording) and the most certain
# scout's prediction.
#   ikaros-py sweep experiments/fig9.yaml --plot fig9.png
description: Fig. 9 - cooperating scouts
graph: ../graphs/multi_agent.yaml
seeds: 10                  # the guards' starting phases and wheel noise differ per seed: mean ± sd over 10
variants:
  reliability: {fusion.method: reliability}
  weighted: {fusion.method: certainty}
  most_certain: {fusion.method: best}
figure: fig9
