# Beyond the paper (issue 22, 5a): tracking capacity.  2-8 guards on the one loop, spread evenly
# around it (the seed still moves them all together and draws the wheel noise); each of the four
# scouts of multi_agent.yaml watches every guard.  Multiple-object tracking in people breaks
# down at about 4-5 targets: where does a scout's error break down?
#   ikaros-py sweep experiments/capacity.yaml --no-recordings     (results.csv per guard and lap)
description: tracking capacity - 2, 3, 4, 6, 8 guards for four scouts
graph: ../graphs/multi_agent.yaml
seeds: 6
figure: variants            # per-lap error per variant: mean over the scouts, and the pooled prediction
variants:
  guards_2:
    sim.robots: [[0, 0, 0], [0, 0, 0], [0.0, -0.3, 1.5708], [0.3, -0.5, 1.5708], [0.55, -0.7, 1.5708], [0.8, -0.9, 1.5708]]
    sim.paths: [[[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]], [[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]], [], [], [], []]
    sim.start: [0.0, 0.5]
    sim.start_jitter: 0.02
    fusion_error.targets: [0, 1]
    scout1.index: 2
    scout1.targets: [0, 1]
    scout2.index: 3
    scout2.targets: [0, 1]
    scout3.index: 4
    scout3.targets: [0, 1]
    scout4.index: 5
    scout4.targets: [0, 1]
  guards_3:
    sim.robots: [[0, 0, 0], [0, 0, 0], [0, 0, 0], [0.0, -0.3, 1.5708], [0.3, -0.5, 1.5708], [0.55, -0.7, 1.5708], [0.8, -0.9, 1.5708]]
    sim.paths: [[[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]], [[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]], [[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]], [], [], [], []]
    sim.start: [0.0, 0.3333, 0.6667]
    sim.start_jitter: 0.02
    fusion_error.targets: [0, 1, 2]
    scout1.index: 3
    scout1.targets: [0, 1, 2]
    scout2.index: 4
    scout2.targets: [0, 1, 2]
    scout3.index: 5
    scout3.targets: [0, 1, 2]
    scout4.index: 6
    scout4.targets: [0, 1, 2]
  guards_4:
    sim.robots: [[0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0.0, -0.3, 1.5708], [0.3, -0.5, 1.5708], [0.55, -0.7, 1.5708], [0.8, -0.9, 1.5708]]
    sim.paths: [[[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]], [[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]], [[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]], [[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]], [], [], [], []]
    sim.start: [0.0, 0.25, 0.5, 0.75]
    sim.start_jitter: 0.02
    fusion_error.targets: [0, 1, 2, 3]
    scout1.index: 4
    scout1.targets: [0, 1, 2, 3]
    scout2.index: 5
    scout2.targets: [0, 1, 2, 3]
    scout3.index: 6
    scout3.targets: [0, 1, 2, 3]
    scout4.index: 7
    scout4.targets: [0, 1, 2, 3]
  guards_6:
    sim.robots: [[0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0.0, -0.3, 1.5708], [0.3, -0.5, 1.5708], [0.55, -0.7, 1.5708], [0.8, -0.9, 1.5708]]
    sim.paths: [[[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]], [[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]], [[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]], [[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]], [[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]], [[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]], [], [], [], []]
    sim.start: [0.0, 0.1667, 0.3333, 0.5, 0.6667, 0.8333]
    sim.start_jitter: 0.02
    fusion_error.targets: [0, 1, 2, 3, 4, 5]
    scout1.index: 6
    scout1.targets: [0, 1, 2, 3, 4, 5]
    scout2.index: 7
    scout2.targets: [0, 1, 2, 3, 4, 5]
    scout3.index: 8
    scout3.targets: [0, 1, 2, 3, 4, 5]
    scout4.index: 9
    scout4.targets: [0, 1, 2, 3, 4, 5]
  guards_8:
    sim.robots: [[0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0.0, -0.3, 1.5708], [0.3, -0.5, 1.5708], [0.55, -0.7, 1.5708], [0.8, -0.9, 1.5708]]
    sim.paths: [[[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]], [[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]], [[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]], [[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]], [[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]], [[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]], [[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]], [[-0.8, 0.1], [0.8, 0.1], [0.8, 0.8], [-0.8, 0.8]], [], [], [], []]
    sim.start: [0.0, 0.125, 0.25, 0.375, 0.5, 0.625, 0.75, 0.875]
    sim.start_jitter: 0.02
    fusion_error.targets: [0, 1, 2, 3, 4, 5, 6, 7]
    scout1.index: 8
    scout1.targets: [0, 1, 2, 3, 4, 5, 6, 7]
    scout2.index: 9
    scout2.targets: [0, 1, 2, 3, 4, 5, 6, 7]
    scout3.index: 10
    scout3.targets: [0, 1, 2, 3, 4, 5, 6, 7]
    scout4.index: 11
    scout4.targets: [0, 1, 2, 3, 4, 5, 6, 7]
