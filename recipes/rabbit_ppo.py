"""Train the RABBIT HL policy from scratch: LSTM PPO over the FL task-space env (paper Sec. IV).

    python recipes/rabbit_ppo.py --preset default --log.run-dir runs/rabbit_ppo
    python recipes/rabbit_ppo.py --resume runs/rabbit_ppo          # continue exactly

Evaluation (every log.eval_every iterations): deterministic policy on the SWEEP speed profile
(-1..1 m/s, 0.5 m/s steps) over eval seeds not used for training; speed RMSE and falls.
"""

from dataclasses import dataclass, field

import tyro

from envs import TrainingEnvFactory
from envs.scenarios import SWEEP
from tsl_rl.evaluate import evaluate_policy
from tsl_rl.train import LogConfig, TrainConfig, train

ROBOT = "rabbit"


@dataclass
class Config:
    """RABBIT PPO run."""

    train: TrainConfig = field(default_factory=lambda: TrainConfig(
        iterations=400, log=LogConfig(run_dir=f"runs/{ROBOT}_ppo", eval_every=10)))
    num_worlds: int = 32  # worlds per batched env (per worker)
    slope_max_deg: float = 0.0  # training slopes drawn from [0, slope_max_deg]
    eval_seeds: tuple[int, ...] = (1001, 1002, 1003, 1004, 1005)  # never used for training
    resume: str = ""  # RUN_DIR to continue


PRESETS = {
    "default": Config(),
    "smoke": Config(train=TrainConfig(iterations=2, steps_per_iter=40, log=LogConfig(
        run_dir=f"runs/{ROBOT}_smoke", eval_every=2, wandb=False, progress=False)), num_worlds=2,
        eval_seeds=(1001,)),
}


def main(cfg: Config) -> dict:
    env_kw = dict(slope_range_deg=(0.0, cfg.slope_max_deg))
    env_fn = TrainingEnvFactory(ROBOT, cfg.train.policy, num_worlds=cfg.num_worlds, **env_kw)
    eval_env = TrainingEnvFactory(ROBOT, cfg.train.policy, num_worlds=len(cfg.eval_seeds), speed_profile=SWEEP,
                                  **env_kw)()
    steps = eval_env.base_env.cfg.episode_steps

    def eval_fn(actor):
        runs = [evaluate_policy(eval_env, actor, steps, seed) for seed in cfg.eval_seeds]
        return {"speed_rmse": max(r["speed_rmse"] for r in runs), "falls": sum(r["falls"] for r in runs),
                "return": sum(r["return"] for r in runs) / len(runs)}

    return train(cfg.train, env_fn, eval_fn, resume=cfg.resume or None)


if __name__ == "__main__":
    main(tyro.extras.overridable_config_cli({k: (k, v) for k, v in PRESETS.items()}))
