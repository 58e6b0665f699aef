# Beyond the paper (issue 22, 5b; the paper's future work: "instruct the agent to move to a better
# position"): scouts that drive to a vantage point they learn (graphs/moving_scouts.yaml: for two
# laps each scout remembers where its tracker put the guards, then drives to the point within 0.4 m
# from which most of those places are in line of sight) against the same scouts kept still
# (move: false, the paper's scouts; the guards' starts and noise are the same per seed).
# (and both with every field all around, fov 360)
# results.csv: per observer (scout1-4, fusion) x guard x lap, mean_error (m) and seen_fraction.
#   ikaros-py sweep experiments/moving.yaml --no-recordings --workers 2
description: beyond the paper - scouts that move to a vantage point against still scouts
graph: ../graphs/moving_scouts.yaml
ticks: 4700                # ten complete laps of the guards
seeds: 10
results: multi_agent
figure: variants            # per-lap error per variant: mean over the scouts, and the pooled prediction
variants:
  still: {move: false}
  moving: {move: true}
  # the same with fields all around (fov 360: every place in line of sight is seen): what moving
  # gains where the only limit is line of sight, not where a 60-degree head looks
  still_fov360: {move: false, scout1.visual_filter.fov: 360, scout2.visual_filter.fov: 360,
                 scout3.visual_filter.fov: 360, scout4.visual_filter.fov: 360}
  moving_fov360: {move: true, scout1.visual_filter.fov: 360, scout2.visual_filter.fov: 360,
                  scout3.visual_filter.fov: 360, scout4.visual_filter.fov: 360}
