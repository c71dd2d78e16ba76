"""Train the Walker2D HL policy from scratch: LSTM PPO over the FL task-space env.

    python recipes/walker2d_ppo.py default --train.log.run-dir runs/walker2d_ppo
    python recipes/walker2d_ppo.py default --resume runs/walker2d_ppo      # continue exactly
    python recipes/walker2d_ppo.py smoke                                  # seconds

Every train.log.eval_every iterations the deterministic policy runs the SWEEP speed profile
(-1..1 m/s in 0.5 m/s steps) on worlds seeded apart from training; eval.csv gets its speed RMSE
and falls. See recipes/task_space_ppo.py for the shared config.
"""

import tyro
from task_space_ppo import main, presets

if __name__ == "__main__":
    main("walker2d", tyro.extras.overridable_config_cli({k: (k, v) for k, v in presets("walker2d").items()}))
