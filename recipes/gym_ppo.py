"""The same trainer on any Gymnasium task with a Box action space (the trainer is generic).

    python recipes/gym_ppo.py --preset pendulum            # Pendulum-v1, the recorded budget (the default)
    python recipes/gym_ppo.py --preset hopper --train.seed 1
    python recipes/gym_ppo.py --env-id InvertedPendulum-v5  # any Box-action task on the default settings

Gymnasium's MuJoCo tasks give float64 observations: they are cast to float32 (TorchRL's
DoubleToFloat), the policy's dtype. Discrete action spaces (CartPole) are refused with a clear
error: the policy is a bounded Gaussian over a Box.

Pendulum-v1 budget and the return it reached are recorded in bench/results_pendulum.md.
"""

import dataclasses
import sys
from dataclasses import dataclass, field

import tyro
from torchrl.data import Bounded
from torchrl.envs import DoubleToFloat, GymEnv, TransformedEnv

from tsl_rl.evaluate import evaluate_policy
from tsl_rl.experiment import preset_argv
from tsl_rl.policy import PolicyConfig
from tsl_rl.ppo import PPOConfig
from tsl_rl.train import LogConfig, TrainConfig, TrainingEnvFactory, train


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


PRESET_HELP = {
    "pendulum": "Pendulum-v1 for 150 iterations x 8 envs x 200 steps = 240k steps (bench/results_pendulum.md)",
    "hopper": "Hopper-v5 (gymnasium[mujoco]) for 500 iterations on the same settings",
}


def presets() -> dict:
    """Named configs (PRESET_HELP); `pendulum` is Config's defaults."""
    hopper = Config(env_id="Hopper-v5")
    hopper.train = dataclasses.replace(hopper.train, iterations=500,
                                       log=dataclasses.replace(hopper.train.log, run_dir="runs/gym_hopper"))
    return {"pendulum": Config(), "hopper": hopper}


class GymBase:
    """Picklable factory of the base env: `num_envs` copies of Gymnasium task `env_id` in one
    TorchRL GymEnv, observations cast to float32; a task whose actions are not a continuous Box is
    refused by name. tsl_rl.train.TrainingEnvFactory adds the training transforms."""

    def __init__(self, env_id: str, num_envs: int):
        self.env_id, self.num_envs = env_id, num_envs

    def __call__(self):
        env = GymEnv(self.env_id, num_envs=self.num_envs)
        spec = env.action_spec
        if not isinstance(spec, Bounded) or not spec.dtype.is_floating_point:
            env.close()
            raise ValueError(f"{self.env_id}: action space {type(spec).__name__} ({spec.dtype}) is not supported; "
                             f"the policy is a bounded Gaussian and needs a continuous Box action space "
                             f"(e.g. Pendulum-v1, Hopper-v5), not a discrete one")
        return TransformedEnv(env, DoubleToFloat())


def main(cfg: Config) -> dict:
    env_fn = TrainingEnvFactory(GymBase(cfg.env_id, cfg.num_envs), cfg.train.policy)
    eval_env = env_fn()

    def eval_fn(actor):
        r = evaluate_policy(eval_env, actor, cfg.train.steps_per_iter, seed=12345)
        r["table/episodes"] = r.pop("per_world")  # one row per env: a W&B table
        return r

    return train(cfg.train, env_fn, eval_fn, resume=cfg.resume or None)


def parse(argv) -> Config:
    """A preset (--preset NAME or the positional NAME; default pendulum), then overrides of every
    Config field (--env-id, --train.seed 1, --resume auto ...)."""
    table = presets()
    argv = preset_argv(argv, table)
    if not argv or argv[0].startswith("-"):
        argv = ["pendulum", *argv]
    return tyro.extras.overridable_config_cli({k: (PRESET_HELP[k], v) for k, v in table.items()}, args=argv,
                                              description=__doc__)


if __name__ == "__main__":
    main(parse(sys.argv[1:]))
