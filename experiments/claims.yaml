# The paper's claims across seeds: every condition below runs once per seed, and
# claims.md reports each claim of Figs 3, 6, 7, 8 and 9 as mean +- sd over the seeds and
# whether it holds.  The seed moves what an experiment does not control (the guards' start
# phase and wheel noise; in the car runs, run k's start).  The graphs run as shipped: robots'
# bodies block sight; `visibility: points` gives the paper's rule (robots_occlude false).
# The conditions run as sweeps (ikaros_py.sweep) into --out (default runs/claims); the per-lap
# error is the README's ("The per-lap error"), the one of results.csv and the figures.
#   python -m ikaros_paper.claims experiments/claims.yaml -o claims.md      (360 runs: ~9 min on 2 idle cores)
description: the paper's claims, over seeds
seeds: 10
ticks: 4700                  # ten complete laps of the guards (a lap is 460 ticks plus the noise)
visibility: bodies
car_ticks: 1500              # four passages of the car through each tunnel
workers: 2
# every condition with this project's rules and with the paper's (--set rules=paper), side by side;
# the exit status follows the first
rules: [project, paper]
# fov60 and openings_medium_0.20m are the default condition (run once).  The experiments beyond
# the paper: experiments/beyond.yaml.
conditions: [default, fov30, fov60, fov120, fov180, fov360, openings_narrow_0.10m, openings_medium_0.20m,
             openings_wide_0.35m, car_color, car_motion, car_two_tunnels, car_uturn,
             # robustness: conditions no other project file uses (claims.py's ROBUST): the guards'
             # speed, the tick duration, the openings' places and width, the scouts' places, the guards' phase,
             # three guards -- each against issue 22's thresholds (table at the end of claims.md)
             robust_speed_0.12, robust_tick_0.05, robust_openings_shifted, robust_openings_0.28m,
             robust_scouts_moved,
             robust_phase_0.3, robust_three_guards]
