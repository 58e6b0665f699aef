# Beyond the paper (issue 22, 5b; the paper's future work: "instruct the agent to move to a better
# position"): scouts that drive to a vantage point they learn (graphs/moving_scouts.yaml: for two
# laps each scout remembers where its tracker put the guards, then drives to the point within 0.4 m
# from which most of those places are in line of sight) against the same scouts kept still
# (move: false, the paper's scouts; the guards' starts and noise are the same per seed).
# results.csv: per observer (scout1-4, fusion) x guard x lap, mean_error (m) and seen_fraction.
#   ikaros-py sweep experiments/moving.yaml --no-recordings --workers 2
description: beyond the paper - scouts that move to a vantage point against still scouts
graph: ../graphs/moving_scouts.yaml
ticks: 4700                # ten complete laps of the guards
seeds: 10
results: multi_agent
variants:
  still: {move: false}
  moving: {move: true}
