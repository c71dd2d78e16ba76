"""Train Digit's HL policy from scratch: LSTM PPO (2 x 256 units, the paper's Digit size) over the
3D task-space env with the TSID low level (envs/digit_env.py).

    python recipes/digit_ppo.py default --train.log.run-dir runs/digit_ppo
    python recipes/digit_ppo.py default --resume runs/digit_ppo        # continue exactly
    python recipes/digit_ppo.py smoke                                   # about a minute

Training draws (v_x, v_y) from [-1.0, 1.5] x [-0.5, 0.5] m/s and slopes from [0, 10] deg (the
paper's ranges). Evaluation runs the SWEEP v_x profile at v_y = 0 on flat ground. One Digit world
step costs ~30 TSID solves (~0.5-1 ms each on this machine): budget ~30 HL steps/s per core, so
long runs belong on a cluster (cluster/README.md). See recipes/task_space_ppo.py for the shared
config.
"""

import dataclasses

import tyro
from task_space_ppo import Config, main

from tsl_rl.collect import CollectorConfig
from tsl_rl.policy import PolicyConfig
from tsl_rl.train import LogConfig, TrainConfig


def digit_presets() -> dict:
    """'default' (the long run) and 'smoke' (tests)."""
    policy = PolicyConfig(hidden=256)
    default = Config(train=TrainConfig(iterations=1000, policy=policy, log=LogConfig(run_dir="runs/digit_ppo")),
                     num_worlds=8, eval_worlds=2, slope_max_deg=10.0)
    smoke = Config(train=TrainConfig(iterations=1, steps_per_iter=8, policy=dataclasses.replace(policy, hidden=32),
                                     collector=CollectorConfig(),
                                     log=LogConfig(run_dir="runs/digit_smoke", eval_every=1, wandb=False,
                                                   progress=False)),
                   num_worlds=2, eval_worlds=1, slope_max_deg=10.0)
    return {"default": default, "smoke": smoke}


if __name__ == "__main__":
    main("digit", tyro.extras.overridable_config_cli({k: (k, v) for k, v in digit_presets().items()}))
