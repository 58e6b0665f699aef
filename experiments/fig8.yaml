# Paper Fig. 8: narrow, medium and wide openings in the wall the guards pass behind.
# The wall at y 0.40-0.50 m has three openings centred on x = -0.5, 0, 0.5; the pillars stay.
#   ikaros-py sweep experiments/fig8.yaml --plot fig8.png
description: Fig. 8 - size of the openings between the obstacles
graph: ../graphs/multi_agent.yaml
seeds: 10                  # the guards' starting phases and wheel noise differ per seed: mean ± sd over 10
variants:
  narrow_0.10m:
    obstacles: [[-1.0, 0.40, -0.55, 0.50], [-0.45, 0.40, -0.05, 0.50], [0.05, 0.40, 0.45, 0.50],
                [0.55, 0.40, 1.0, 0.50], [-0.45, -0.12, -0.30, 0.0], [0.30, -0.12, 0.45, 0.0]]
  medium_0.20m:
    obstacles: [[-1.0, 0.40, -0.6, 0.50], [-0.4, 0.40, -0.1, 0.50], [0.1, 0.40, 0.4, 0.50],
                [0.6, 0.40, 1.0, 0.50], [-0.45, -0.12, -0.30, 0.0], [0.30, -0.12, 0.45, 0.0]]
  wide_0.35m:
    obstacles: [[-1.0, 0.40, -0.675, 0.50], [-0.325, 0.40, -0.175, 0.50], [0.175, 0.40, 0.325, 0.50],
                [0.675, 0.40, 1.0, 0.50], [-0.45, -0.12, -0.30, 0.0], [0.30, -0.12, 0.45, 0.0]]
figure: fig8
