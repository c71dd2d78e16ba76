"""Train the RABBIT HL policy from scratch: LSTM PPO over the FL task-space env.

    python recipes/rabbit_ppo.py --preset default --train.log.run-dir runs/rabbit_ppo
    python recipes/rabbit_ppo.py --preset default --resume runs/rabbit_ppo      # continue exactly
    python recipes/rabbit_ppo.py --preset randomized                             # under domain randomization
    python recipes/rabbit_ppo.py --preset smoke                                  # seconds

Every train.log.eval_every iterations the deterministic policy runs the SWEEP speed profile
(-1..1 m/s in 0.5 m/s steps) on worlds seeded apart from training; eval.csv gets its speed RMSE
and falls. See recipes/task_space_ppo.py for the shared config.
"""

import sys

from task_space_ppo import main, preset_cli

if __name__ == "__main__":
    main("rabbit", preset_cli("rabbit", sys.argv[1:], description=__doc__))
