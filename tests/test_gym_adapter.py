"""The Gymnasium adapters (envs/gym_adapter.py): registered, checked by gymnasium's env checker,
the same worlds as the TorchRL env step for step, SAME_STEP autoreset, and no torch imported."""

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import envs.gym_adapter as ga


def test_every_task_space_env_is_registered_and_passes_gymnasiums_checker():
    from gymnasium.utils.env_checker import check_env  # noqa: PLC0415

    for gym_id in ga.GYM_IDS:
        assert gym_id in gym.registry
    for gym_id in ("tsl_rl/Rabbit-v0", "tsl_rl/Walker2D-v0", "tsl_rl/Digit-v0"):
        env = gym.make(gym_id)
        with pytest.warns(UserWarning):  # gymnasium's advice on unbounded observations and unnormalized actions
            check_env(env.unwrapped, skip_render_check=True)
        obs, _ = env.reset(seed=5)
        assert obs.shape == (9,) and obs.dtype == np.float32
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert np.isfinite(obs).all() and isinstance(reward, float) and "v_avg" in info
        env.close()


@pytest.mark.parametrize("gym_id", ["tsl_rl/Rabbit-v0", "tsl_rl/RabbitE2E-v0"])
def test_vector_env_steps_the_same_worlds_as_the_torchrl_env_and_autoresets_in_the_same_step(gym_id):
    """The task-space and the end-to-end env, each through its numpy core."""
    import torch  # noqa: PLC0415

    from envs import make_env  # noqa: PLC0415

    n, rng = 4, np.random.default_rng(0)
    vec = gym.make_vec(gym_id, num_envs=n, episode_steps=25)
    ref = make_env(ga.GYM_IDS[gym_id], num_worlds=n, episode_steps=25)
    assert isinstance(vec, ga.TaskSpaceVectorEnv)
    assert vec.observation_space.shape == (n, ref.observation_spec["observation"].shape[-1])
    ref.set_seed(11)
    td = ref.reset()
    obs, _ = vec.reset(seed=11)
    np.testing.assert_array_equal(obs, td["observation"].numpy())
    resets = 0
    for _ in range(60):
        a = rng.uniform(vec.action_space.low, vec.action_space.high).astype(np.float32)
        obs, reward, terminated, truncated, info = vec.step(a)
        td["action"] = torch.as_tensor(a)
        out, td = ref.step_and_maybe_reset(td)
        np.testing.assert_allclose(reward, out["next", "reward"].numpy()[:, 0], rtol=0, atol=1e-6)
        np.testing.assert_array_equal(terminated, out["next", "terminated"].numpy()[:, 0])
        done = terminated | truncated
        if done.any():  # the new episodes' observations, the finished ones' last in final_obs
            resets += int(done.sum())
            np.testing.assert_array_equal(info["_final_obs"], done)
            np.testing.assert_allclose(info["final_obs"][done], out["next", "observation"].numpy()[done], atol=1e-6)
        np.testing.assert_allclose(obs, td["observation"].numpy(), atol=1e-6)
    assert resets >= n  # every world ended at least one episode (25-step episodes)


def test_every_registered_env_has_a_numpy_core_and_an_unknown_one_is_refused():
    with pytest.raises(ValueError, match="'nope' has no Gymnasium adapter"):
        ga.make_core("nope")
    import envs  # noqa: PLC0415

    # the registry names each env class's core (no branch on robot names)
    cores = {"walker2d": "TaskSpaceCore", "digit": "SpatialCore", "walker2d_e2e": "EndToEndCore",
             "digit_e2e": "SpatialEndToEndCore"}
    for name, core in cores.items():
        assert type(envs.make_core(name, num_worlds=1)).__name__ == core
    assert set(ga.GYM_IDS.values()) == set(envs.ALL_ENVS)
    envs.REGISTRY["no_core"] = ("tests.nowhere:NoCoreEnv", lambda **kw: envs.make_config("rabbit", **kw))
    try:
        with pytest.raises(ValueError, match="'no_core' has no numpy core"):
            envs.make_core("no_core")
    finally:
        envs.REGISTRY.pop("no_core")
    with pytest.raises(ValueError, match="num_envs must be an integer >= 1, got 0"):
        ga.TaskSpaceVectorEnv("rabbit", num_envs=0)


def test_the_adapter_does_not_import_torch():
    code = ("import sys, gymnasium as gym, envs.gym_adapter\n"
            "for i in ('tsl_rl/Rabbit-v0', 'tsl_rl/RabbitE2E-v0'):\n"
            "    e = gym.make(i); e.reset(seed=0); e.step(e.action_space.sample())\n"
            "print('torch' in sys.modules, 'torchrl' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"], out.stdout + out.stderr
