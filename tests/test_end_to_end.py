"""EndToEndEnv (joint-PD baseline) and its reference gaits. The generic contract tests
(specs, seeding, fuzzing) run over it through ALL_ENVS in test_env_contract.py / test_faults.py."""


import mujoco
import numpy as np
import pytest
import torch

from envs import make_env
from envs.end_to_end import REWARD_TERMS
from envs.reference_gait import load_reference


@pytest.mark.parametrize("robot", ["rabbit", "walker2d"])
def test_reference_gait_regenerates_bit_identically(robot, tmp_path):
    from tests.reference_compare import assert_regenerates  # noqa: PLC0415

    assert_regenerates(robot, tmp_path, atol=1e-8)  # planar: at most the 10th digit differs across CPUs


@pytest.mark.parametrize("robot,speed", [("rabbit", 0.8), ("walker2d", 0.5)])
def test_reference_is_one_walking_cycle(robot, speed):
    ref = load_reference(robot)
    assert ref.speed_command == speed and abs(ref.speed - speed) < 0.05  # measured over the cycle
    assert 0.6 < ref.cycle_duration < 0.9  # two steps of ~0.4 s
    # periodic: the end of the cycle joins its start (joint angles within 0.05 rad)
    q_end, _ = ref.at(1.0 - 1e-9)
    assert np.max(np.abs(q_end[3:] - ref.qpos[0, 3:])) < 0.05
    assert abs(q_end[0] - ref.speed * ref.cycle_duration) < 1e-2
    # the legs swap roles half a cycle later (mirror symmetry of a planar biped)
    half = ref.at(0.5)[0]
    n = (len(half) - 3) // 2
    assert np.max(np.abs(half[3:3 + n] - ref.qpos[0, 3 + n:])) < 0.1


def test_observation_layout_and_weights():
    env = make_env("rabbit_e2e", num_worlds=3)
    env.set_seed(0)
    td = env.rollout(5, break_when_any_done=False)
    assert abs(sum(env.cfg.reward.reward_weights) - 1.0) < 1e-9 and env.REWARD_TERMS == REWARD_TERMS
    obs = td["next", "observation"][:, -1].numpy()
    nj = env.nj
    for i, world in enumerate(env.worlds):
        d = world.d
        assert np.allclose(obs[i, 5:5 + nj], d.qpos[env.joint_qpos], atol=1e-6)
        assert np.allclose(obs[i, 5 + nj:5 + 2 * nj], d.qvel[env.joint_dof], atol=1e-4)
        ph = env.phase[i] * 2 * np.pi
        assert np.allclose(obs[i, -3:-1], [np.sin(ph), np.cos(ph)], atol=1e-6)
        assert obs[i, -1] == pytest.approx(env.v_des[i, 0], abs=1e-6)
        assert obs[i, 1] == pytest.approx(world.torso_pitch(), abs=1e-6)


def test_pd_runs_at_the_physics_rate_with_torque_limit():
    env = make_env("walker2d_e2e", num_worlds=1)
    env.set_seed(1)
    td = env.reset()
    d, m = env.worlds[0].d, env.model
    target = env.action_spec.space.high[0].numpy().astype(float)  # far targets: some motors saturate
    q0, v0 = d.qpos[env.joint_qpos].copy(), d.qvel[env.joint_dof].copy()
    # the servo force of the first tick from the state before it
    expect = np.clip(np.array(env.cfg.joint_pd.kp) * (target - q0) - np.array(env.cfg.joint_pd.kd) * v0,
                     -np.array(env.task.torque_limit), np.array(env.task.torque_limit))
    d2 = mujoco.MjData(m)
    d2.qpos[:], d2.qvel[:], d2.ctrl[:] = d.qpos, d.qvel, target
    mujoco.mj_forward(m, d2)
    assert np.allclose(d2.actuator_force, expect, atol=1e-9)
    assert np.any(np.abs(expect) == np.array(env.task.torque_limit))  # the clamp was exercised
    td["action"] = torch.as_tensor(target, dtype=torch.float32)[None]
    out = env.step(td)["next"]
    at_limit = np.sum(np.abs(d.actuator_force) >= np.array(env.task.torque_limit) - 1e-9)
    assert out["info", "saturated"].item() == at_limit
    assert d.time == pytest.approx(env.cfg.episode.ticks_per_step * m.opt.timestep)


def test_reference_init_puts_a_foot_on_the_ground_at_random_phases():
    env = make_env("rabbit_e2e", num_worlds=8, init_qvel_std=0.0, init_qpos_std=0.0)
    env.set_seed(3)
    env.reset()
    assert len(set(np.round(env.phase, 6))) == 8 and np.all((env.phase >= 0) & (env.phase < 1))
    for world in env.worlds:
        gaps = [world.contact_point(leg)[2] - world.ground_height(world.contact_point(leg)[0]) for leg in (0, 1)]
        assert min(gaps) == pytest.approx(0.0, abs=1e-9) and max(gaps) < 0.2
    q_ref = env.reference.at(env.phase)[0]
    assert np.allclose([w.d.qpos[3:] for w in env.worlds], q_ref[:, 3:], atol=1e-12)


def test_stand_init_matches_task_space_start():
    env = make_env("rabbit_e2e", num_worlds=2, init="stand", init_qvel_std=0.0)
    env.set_seed(0)
    env.reset()
    assert np.all(env.phase == 0)
    for world in env.worlds:
        heights = [world.contact_point(leg)[2] for leg in (0, 1)]
        assert np.allclose(heights, 0.0, atol=1e-8)


@pytest.mark.parametrize("overrides,match", [
    (dict(kp=(1.0, 2.0), kd=(1.0, 1.0)), "4 motors"),
    (dict(kp=(0.0, 1.0, 1.0, 1.0)), "kp"),
    (dict(init="random"), "init must be one of"),
    (dict(action_half_range=-1.0), "action_half_range"),
    (dict(reward_weights=(1.0, 0.0)), "reward_weights needs 3"),
    (dict(low_level="fast"), "unknown EndToEndConfig keys \\['low_level'\\]"),
    (dict(speed_range=(1.0, -1.0)), "speed_range"),
])
def test_bad_end_to_end_config_rejected(overrides, match):
    with pytest.raises(ValueError, match=match):
        make_env("rabbit_e2e", **overrides)


def test_missing_reference_names_the_script(tmp_path):
    with pytest.raises(FileNotFoundError, match="make_reference_gait.py --robot rabbit"):
        make_env("rabbit_e2e", reference_file=str(tmp_path / "none.csv"))


def test_residual_action_tracks_the_reference_at_zero():
    env = make_env("rabbit_e2e", num_worlds=2, action_residual=True, action_half_range=0.5)
    env.set_seed(0)
    td = env.reset()
    assert torch.equal(env.action_spec.space.high[0], torch.full((4,), 0.5))
    phase = env.phase.copy()
    td["action"] = torch.zeros(2, 4)
    env.step(td)
    nxt = (phase + env.dt_hl / env.reference.cycle_duration()) % 1.0
    q_ref = env.reference.at(nxt)[0][:, env.joint_qpos]
    assert np.allclose([w.d.ctrl for w in env.worlds], q_ref, atol=1e-12)
