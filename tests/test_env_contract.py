import numpy as np
import pytest
import torch
from torchrl.envs import check_env_specs

from envs import ALL_ENVS, make_config, make_env
from envs.task_space import TaskSpaceConfig


@pytest.mark.parametrize("name", ALL_ENVS)
def test_check_env_specs_batched(name):
    env = make_env(name, num_worlds=3)
    check_env_specs(env, seed=0)


@pytest.mark.parametrize("name", ALL_ENVS)
def test_same_seed_same_rollout(name):
    def run():
        torch.manual_seed(0)  # random actions come from torch's generator
        env = make_env(name, num_worlds=2)
        env.set_seed(7)
        return env.rollout(5, break_when_any_done=False)

    a, b = run(), run()
    assert torch.equal(a["next", "observation"], b["next", "observation"])
    assert torch.equal(a["action"], b["action"])


@pytest.mark.parametrize("name", ALL_ENVS)
def test_reward_terms_sum_to_reward(name):
    env = make_env(name, num_worlds=3)
    env.set_seed(0)
    td = env.rollout(4, break_when_any_done=False)
    assert set(td["next", "reward_terms"].keys()) == set(env.REWARD_TERMS)
    terms = torch.cat([td["next", "reward_terms", k] for k in env.REWARD_TERMS], dim=-1)
    w = torch.tensor(env.cfg.reward_weights, dtype=torch.float32)
    assert torch.allclose((terms * w).sum(-1, keepdim=True), td["next", "reward"], atol=1e-6)


def test_partial_reset_only_masked_worlds():
    env = make_env("rabbit", num_worlds=3)
    env.set_seed(0)
    td = env.reset()
    for _ in range(3):
        td = env.step(env.rand_action(td))["next"]
    before = [w.d.qpos.copy() for w in env.worlds]
    steps_before = td["info", "episode_step"].clone()
    mask = torch.tensor([[False], [True], [False]])
    out = env.reset(td.clone().set("_reset", mask))
    assert np.array_equal(env.worlds[0].d.qpos, before[0])
    assert np.array_equal(env.worlds[2].d.qpos, before[2])
    assert not np.array_equal(env.worlds[1].d.qpos, before[1])
    assert out["info", "episode_step"][1].item() == 0
    assert out["info", "episode_step"][0].item() == steps_before[0].item()


def test_nan_action_raises_naming_key():
    env = make_env("rabbit", num_worlds=2)
    td = env.reset()
    td["action"] = torch.tensor([[0.1, 0.0, 0.0, 0.0], [float("nan"), 0.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match="'action'.*worlds \\[1\\]"):
        env.step(td)


def test_out_of_range_action_clipped_and_counted():
    env = make_env("rabbit", num_worlds=1)
    td = env.reset()
    td["action"] = torch.tensor([[5.0, 0.0, -3.0, 0.0]])
    out = env.step(td)["next"]
    assert out["info", "clipped"].item() == 2


def test_unknown_config_key_rejected():
    with pytest.raises(ValueError, match="unknown TaskSpaceConfig keys \\['speedrange'\\]"):
        make_config("rabbit", speedrange=(0, 1))
    with pytest.raises(ValueError, match="unknown robot 'digit2'"):
        TaskSpaceConfig.for_robot("digit2")
    with pytest.raises(ValueError, match="speed_range"):
        make_config("rabbit", speed_range=(1.0, -1.0))


def test_every_registered_env_names_its_robot_and_the_robot_its_traits():
    """The registry says which robot each env drives (ENV_ROBOT, checked against the env's own
    config) and what the recipes need to know about it (RobotTraits: lateral commands, network
    width, low level name, training slopes), so recipes need not branch on robot names."""
    import pytest  # noqa: PLC0415

    import envs  # noqa: PLC0415

    assert set(envs.ENV_ROBOT) == set(envs.REGISTRY)
    for name in envs.REGISTRY:
        cfg = envs.make_config(name)
        assert cfg.robot == envs.robot_of(name), name
        traits = envs.robot_traits(name)
        assert traits.lateral == hasattr(cfg, "speed_range_y"), name  # only 3D envs take a lateral command
        lo, hi = traits.train_slopes_deg
        assert lo <= hi and traits.hidden in (128, 256) and traits.reference_gait_speed > 0
    assert envs.robot_traits("digit").low_level == "TSID" and envs.robot_traits("rabbit_real").low_level == "FL"
    with pytest.raises(ValueError, match="unknown env 'cassie'"):
        envs.robot_of("cassie")
