"""Speed-command profiles for training and evaluation: ((t [s], v_x^d [m/s]), ...) piecewise
constant, for TaskSpaceConfig.speed_profile."""

# sweeps [-1, 1] m/s in 0.5 m/s steps held 1.5 s each (9 s episode)
SWEEP = ((0.0, 0.5), (1.5, 1.0), (3.0, 0.5), (4.5, 0.0), (6.0, -0.5), (7.5, -1.0))

# aggressive changes in [-1, 1] m/s (jumps of 1 to 1.75 m/s), for the LL-agnosticism figure
AGGRESSIVE = ((0.0, 0.0), (1.0, 1.0), (2.5, -0.5), (4.0, 0.75), (5.5, -1.0), (7.0, 0.5))

# forward speeds in 0.25 m/s stairs held 3 s each (15 s), for the RL-comparison figure
STAIRS = ((0.0, 0.0), (3.0, 0.25), (6.0, 0.5), (9.0, 0.75), (12.0, 1.0))
