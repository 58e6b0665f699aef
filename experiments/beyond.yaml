# Beyond the paper (its stated future work), over seeds, in the same report format:
# guard 1 drives a lane 0.1 m inside the loop the other way round, so a disappearance place has a different
# outcome for each guard: associations shared by the guards (the paper, generalize: all)
# against learned per guard (generalize: per_target); and both on the one shared path, with the
# scouts' 60-degree heads and with fields all around (every outcome seen).
# And a route that forks behind the wall (graphs/branching.yaml, branch taken with p = 0.3):
# the learned probabilities of the two outcomes, and where the prediction heads.
#   python -m ikaros_paper.claims experiments/beyond.yaml -o beyond.md
description: per-target learning against shared learning
seeds: 10
ticks: 4700                  # ten complete laps of the guards
workers: 2
branch_ticks: 10000          # twenty-one laps: twenty passages of the fork after the first lap
conditions: [default, same_per_target, same_shared_360, same_per_target_360, reversed_shared,
             reversed_per_target, branching]
