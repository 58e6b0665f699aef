# Learn, then change the world: scouts trained for ten laps carry their trackers'
# state into a new run (another seed), in the same arena and with the wall's middle opening
# moved from x = 0 to x = 0.2 (walls [-0.4, 0.1] and [0.3, 0.4] instead of [-0.4, -0.1], [0.1, 0.4]).
#   python -m ikaros_paper.relearn experiments/relearn.yaml -o runs/relearn.md
graph: ../graphs/multi_agent.yaml  # relative to this file
seeds: 10
seed_offset: 100                   # the test runs' seeds: another world
train_ticks: 4700                  # ten laps
first_lap_ticks: 1000              # two laps: the first is measured
moved_ticks: 4700                  # ten laps in the changed arena
plateau_margin: 0.1                # back at the plateau: within 10% of the fresh run's laps 5-10
moved_obstacles: [[-1.0, 0.40, -0.6, 0.50], [-0.4, 0.40, 0.1, 0.50], [0.3, 0.40, 0.4, 0.50],
                  [0.6, 0.40, 1.0, 0.50], [-0.45, -0.12, -0.30, 0.0], [0.30, -0.12, 0.45, 0.0]]
