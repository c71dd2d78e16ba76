"""The same trainer on any Gymnasium task with a Box action space (the trainer is generic).

    python recipes/gym_ppo.py --env-id Pendulum-v1
    python recipes/gym_ppo.py --env-id Hopper-v5 --train.iterations 500

Gymnasium's MuJoCo tasks give float64 observations: they are cast to float32 (TorchRL's
DoubleToFloat), the policy's dtype. Discrete action spaces (CartPole) are refused with a clear
error: the policy is a bounded Gaussian over a Box.

Pendulum-v1 budget and the return it reached are recorded in bench/results_pendulum.md.
"""

from dataclasses import dataclass, field

import tyro
from torchrl.data import Bounded
from torchrl.envs import DoubleToFloat, GymEnv, TransformedEnv

from tsl_rl.evaluate import evaluate_policy
from tsl_rl.policy import PolicyConfig
from tsl_rl.ppo import PPOConfig
from tsl_rl.train import LogConfig, TrainConfig, train, training_env


@dataclass
class Config:
    """Gymnasium PPO run."""

    env_id: str = "Pendulum-v1"
    num_envs: int = 8  # gymnasium vector env inside one TorchRL GymEnv
    resume: str = ""  # RUN_DIR to continue exactly, or "auto": continue train.log.run_dir if it holds a checkpoint
    train: TrainConfig = field(default_factory=lambda: TrainConfig(
        iterations=150, steps_per_iter=200, learner_threads=1,
        policy=PolicyConfig(hidden=64, layers=1, std_fraction=0.25),
        ppo=PPOConfig(lr=1e-3, epochs=6, segment_length=50, minibatch_segments=16, gamma=0.95, target_kl=0.0),
        log=LogConfig(run_dir="runs/gym_ppo", eval_every=10, wandb=False)))


class GymFactory:
    """Picklable env factory."""

    def __init__(self, env_id: str, num_envs: int, policy: PolicyConfig):
        self.env_id, self.num_envs, self.policy = env_id, num_envs, policy

    def __call__(self):
        env = GymEnv(self.env_id, num_envs=self.num_envs)
        spec = env.action_spec
        if not isinstance(spec, Bounded) or not spec.dtype.is_floating_point:
            env.close()
            raise ValueError(f"{self.env_id}: action space {type(spec).__name__} ({spec.dtype}) is not supported; "
                             f"the policy is a bounded Gaussian and needs a continuous Box action space "
                             f"(e.g. Pendulum-v1, Hopper-v5), not a discrete one")
        return training_env(TransformedEnv(env, DoubleToFloat()), self.policy)


def main(cfg: Config) -> dict:
    env_fn = GymFactory(cfg.env_id, cfg.num_envs, cfg.train.policy)
    eval_env = env_fn()

    def eval_fn(actor):
        r = evaluate_policy(eval_env, actor, cfg.train.steps_per_iter, seed=12345)
        r["table/episodes"] = r.pop("per_world")  # one row per env: a W&B table
        return r

    return train(cfg.train, env_fn, eval_fn, resume=cfg.resume or None)


if __name__ == "__main__":
    main(tyro.cli(Config, description=__doc__))
