"""Test-session environment, set before any test module imports mujoco or wandb."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # offscreen rendering tests; they skip if EGL is missing
os.environ.setdefault("WANDB_MODE", "offline")
# Ray on loopback only; read when ray is imported, so set before any test module imports it
# (without the first, Ray 2.60 swaps 127.0.0.1 for the machine's external address)
for _k, _v in {"RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0", "RAY_AUTH_MODE": "disabled",
               "RAY_USAGE_STATS_ENABLED": "0"}.items():
    os.environ.setdefault(_k, _v)


import pytest  # noqa: E402


def write_actor_checkpoint(path, env: str, seed: int = 0, **env_overrides):
    """An untrained, loadable actor-only checkpoint of registered env `env` at `path`: the robot's
    network size (envs.robot_traits), its recipe (robot, env, env_overrides) embedded, the trainer's
    key layout (tsl_rl.train.load_actor reads it). Tests that need a checkpoint of some env but not a
    trained policy build one with this instead of reading results/."""
    import dataclasses  # noqa: PLC0415

    import torch  # noqa: PLC0415

    import envs  # noqa: PLC0415
    from tsl_rl import checkpoint as ckpt_io  # noqa: PLC0415
    from tsl_rl.policy import ActorCritic, PolicyConfig  # noqa: PLC0415

    base = envs.make_env(env, num_worlds=1, **env_overrides)
    pcfg = PolicyConfig(hidden=envs.robot_traits(env).hidden)
    torch.manual_seed(seed)
    ac = ActorCritic(pcfg, base.observation_spec["observation"].shape[-1], base.action_spec)
    recipe = {"robot": envs.robot_of(env), "env": env,
              "env_overrides": {k: list(v) if isinstance(v, tuple) else v for k, v in env_overrides.items()}}
    ckpt_io.save(path, {"iteration": 1, "frames": 0, "wall_s": 0.0, "actor": ac.actor.state_dict(),
                        "config": {"policy": dataclasses.asdict(pcfg)}, "recipe": recipe,
                        "note": "test fixture: untrained actor (tests/conftest.py)"})
    return path


@pytest.fixture(scope="session")
def actor_checkpoint(tmp_path_factory):
    """actor_checkpoint(env, **env_overrides) -> the path of write_actor_checkpoint's file, built
    once per session and arguments."""
    made = {}

    def make(env: str, **env_overrides):
        key = (env, repr(sorted(env_overrides.items())))
        if key not in made:
            made[key] = write_actor_checkpoint(tmp_path_factory.mktemp(env) / f"{env}.pt", env, **env_overrides)
        return made[key]

    return make
