"""Gymnasium adapters of the registered envs, for code outside TorchRL (SB3, CleanRL, your own loop).

Both wrap the numpy cores (envs.make_core: envs/task_space_core.py, envs/spatial_core.py and the
end-to-end baselines' envs/end_to_end_core.py, envs/spatial_end_to_end_core.py: the same physics, low
level, observation and reward as the TorchRL env), so they import neither torch nor TorchRL:

    import gymnasium as gym
    import envs.gym_adapter  # registers the ids below

    env = gym.make("tsl_rl/Rabbit-v0")                            # one world
    vec = gym.make_vec("tsl_rl/Digit-v0", num_envs=8)             # natively batched: 8 worlds, one core
    env = gym.make("tsl_rl/Walker2D-v0", slope_range_deg=(-5, 5))  # any env config field as a kwarg

Task-space envs (Rabbit, RabbitReal, Walker2D, Digit): observation: the 9-d reduced state (x, y,
Lx, Ly, e_vx, e_vy, vx_d, vy_d, alpha), float32. Action: the 4-d task-space command (p_sw_x,
p_sw_y, torso pitch, height offset), float32, within the robot's bounds (outside them it is
clipped and counted in info["clipped"]); one step is one HL step (30 ms). The end-to-end baselines
(RabbitE2E, Walker2DE2E, DigitE2E): the observation and PD-target action of envs/end_to_end.py and
envs/spatial_end_to_end.py, also at 33.3 Hz. Episodes end by a fall (terminated) or the episode
length / a simulator failure (truncated). The vector env resets finished worlds in the same step
(gymnasium's SAME_STEP autoreset): the returned observation is the new episode's, the last one is
in info["final_obs"][i] with info["_final_obs"][i] set.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv

import envs

# gymnasium id -> registered env name (envs.REGISTRY): the task-space envs and the end-to-end baselines
GYM_IDS = {"tsl_rl/Rabbit-v0": "rabbit", "tsl_rl/RabbitReal-v0": "rabbit_real", "tsl_rl/Walker2D-v0": "walker2d",
           "tsl_rl/Digit-v0": "digit", "tsl_rl/RabbitE2E-v0": "rabbit_e2e", "tsl_rl/Walker2DE2E-v0": "walker2d_e2e",
           "tsl_rl/DigitE2E-v0": "digit_e2e"}


def make_core(env: str, num_worlds: int = 1, **overrides):
    """The numpy core of env `env` (a name in GYM_IDS' values) with config overrides."""
    if env not in GYM_IDS.values():
        raise ValueError(f"env {env!r} has no Gymnasium adapter; expected one of {sorted(GYM_IDS.values())}")
    return envs.make_core(env, num_worlds=num_worlds, **overrides)


def _spaces(core, batch: int | None):
    shape = (core.obs.shape[-1],) if batch is None else (batch, core.obs.shape[-1])
    obs = spaces.Box(-np.inf, np.inf, shape=shape, dtype=np.float32)
    low, high = core.low.astype(np.float32), core.high.astype(np.float32)
    if batch is not None:
        low, high = np.tile(low, (batch, 1)), np.tile(high, (batch, 1))
    return obs, spaces.Box(low, high, dtype=np.float32)


class TaskSpaceGymEnv(gym.Env):
    """One world of a registered env (task-space or end-to-end) as a gymnasium.Env."""

    metadata = {"render_modes": []}

    def __init__(self, env: str = "rabbit", **overrides):
        self.core = make_core(env, 1, **overrides)
        self.name = env
        self.observation_space, self.action_space = _spaces(self.core, None)
        self.dt = self.core.dt_hl

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self.core.seed_np(seed)
        obs = self.core.reset_np()
        return obs[0].astype(np.float32), {}

    def step(self, action):
        obs, reward, terminated, truncated, info = self.core.step_np(np.asarray(action, dtype=float)[None])
        return (obs[0].astype(np.float32), float(reward[0]), bool(terminated[0]), bool(truncated[0]),
                {k: v[0] for k, v in info.items()})


class TaskSpaceVectorEnv(VectorEnv):
    """`num_envs` worlds of a registered env in one natively batched core (no subprocesses)."""

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(self, env: str = "rabbit", num_envs: int = 1, **overrides):
        if not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        self.core = make_core(env, num_envs, **overrides)
        self.name, self.num_envs = env, num_envs
        self.single_observation_space, self.single_action_space = _spaces(self.core, None)
        self.observation_space, self.action_space = _spaces(self.core, num_envs)
        self.dt = self.core.dt_hl

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self.core.seed_np(int(seed if np.isscalar(seed) else seed[0]))
        return self.core.reset_np().astype(np.float32), {}

    def step(self, actions):
        obs, reward, terminated, truncated, info = self.core.step_np(np.asarray(actions, dtype=float))
        done = terminated | truncated
        info = dict(info)
        if done.any():
            final = np.zeros_like(obs, dtype=np.float32)
            final[done] = obs[done]
            info["final_obs"], info["_final_obs"] = final, done.copy()
            obs = self.core.reset_np(done)
        return obs.astype(np.float32), reward.astype(np.float64), terminated, truncated, info


def register_envs() -> None:
    """Register GYM_IDS with gymnasium (idempotent; done on import)."""
    for gym_id, name in GYM_IDS.items():
        if gym_id not in gym.registry:
            gym.register(id=gym_id, entry_point="envs.gym_adapter:TaskSpaceGymEnv", kwargs={"env": name},
                         vector_entry_point="envs.gym_adapter:TaskSpaceVectorEnv",
                         max_episode_steps=None, disable_env_checker=False)


register_envs()
