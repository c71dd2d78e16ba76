"""SpatialEndToEndEnv (Digit's joint-PD baseline) and its reference gait. The generic contract
tests (specs, seeding, reward sums, fuzzing) run over it through ALL_ENVS in test_env_contract.py
and test_faults.py."""

from pathlib import Path

import mujoco
import numpy as np
import pytest
import torch

from envs import make_core, make_env
from envs.reference_gait import load_reference
from envs.robots import load_model
from envs.spatial_end_to_end import REWARD_TERMS, default_gains, obs_dim
from envs.spatial_env import torso_rpy


def test_digit_reference_gait_regenerates_bit_identically(tmp_path):
    from tests.reference_compare import assert_regenerates  # noqa: PLC0415

    # recorded after seconds of TSID walking: last-bit differences across CPUs grow. Measured
    # against the committed file (2026-12-20, an AMD EPYC machine; the same bytes from a432386's
    # code and today's): max |dqpos| 2.7e-4, max |dqvel| 2.3e-3 (rad/s or m/s, of ~1 m/s walking)
    assert_regenerates("digit", tmp_path, atol=1e-3, atol_qvel=1e-2)


def test_per_speed_reference_regenerates(tmp_path):
    """The stepping-in-place cycle of the per-speed set (make_reference_gait.py --speeds 0), as the
    single reference above."""
    from tests.reference_compare import assert_regenerates  # noqa: PLC0415

    # stepping in place amplifies last-bit differences more: on another machine (2026-12-24, "AMD
    # EPYC", a fresh install) max |dqpos| 2.1e-3 and max |dqvel| 1.05e-2 against the committed file,
    # while the walking cycle above stayed within 1e-3 / 1e-2; the gait's joint swings are ~0.1-1 rad
    assert_regenerates("digit", tmp_path, atol=5e-3, atol_qvel=5e-2, speed=0.0)


def test_digit_reference_is_one_forward_walking_cycle():
    ref = load_reference("digit")
    assert ref.speed_command == 0.8 and abs(ref.speed - 0.8) < 0.06  # measured over the cycle
    assert 0.7 < ref.cycle_duration < 0.9  # two steps of ~0.4 s
    q_end, _ = ref.at(1.0 - 1e-9)
    assert np.max(np.abs(q_end[7:] - ref.qpos[0, 7:])) < 0.05  # periodic joint angles
    assert abs(q_end[0] - ref.speed * ref.cycle_duration) < 1e-2
    assert np.allclose(np.linalg.norm(ref.qpos[:, 3:7], axis=1), 1.0, atol=1e-9)
    y = ref.qpos[:, 1]  # lateral sway about 0 (made relative to its mean), one period per cycle
    assert abs(y.mean()) < 1e-9 and 0.005 < y.max() < 0.06 and np.sum(np.diff(np.sign(y)) != 0) <= 3
    yaw = [torso_rpy(q)[2] for q in ref.qpos[:, 3:7]]
    assert np.max(np.abs(yaw)) < 0.1  # walks straight


def test_observation_layout_and_reward_terms():
    env = make_env("digit_e2e", num_worlds=2, slope_range_deg=(0.0, 0.0))
    env.set_seed(0)
    td = env.rollout(4, break_when_any_done=False)
    assert abs(sum(env.cfg.reward.reward_weights) - 1.0) < 1e-9 and env.REWARD_TERMS == REWARD_TERMS
    obs = td["next", "observation"][:, -1].numpy()
    assert obs.shape == (2, obs_dim(20)) == (2, 55)
    for i, w in enumerate(env.worlds):
        d = w.d
        assert obs[i, 0] == pytest.approx(d.qpos[2], abs=1e-6)  # flat ground
        assert np.allclose(obs[i, 1:5], d.qpos[3:7], atol=1e-6)
        assert np.allclose(obs[i, 5:11], d.qvel[0:6], atol=1e-4)
        assert np.allclose(obs[i, 11:31], d.qpos[env.joint_qpos], atol=1e-6)
        assert np.allclose(obs[i, 31:51], d.qvel[env.joint_dof], atol=1e-4)
        ph = 2 * np.pi * env.phase[i]
        assert np.allclose(obs[i, 51:53], [np.sin(ph), np.cos(ph)], atol=1e-6)
        assert np.allclose(obs[i, 53:55], env.v_des[i], atol=1e-6)
        roll, pitch, yaw = torso_rpy(d.qpos[3:7])
        r_orient = td["next", "reward_terms", "r_orient"][i, -1].item()
        assert r_orient == pytest.approx(np.exp(-(roll**2 + pitch**2 + yaw**2) / 0.2**2), abs=1e-5)


def test_pd_servos_at_the_physics_rate_with_the_motor_limits():
    env = make_env("digit_e2e", num_worlds=1, slope_range_deg=(0.0, 0.0))
    env.set_seed(1)
    td = env.reset()
    d, m = env.worlds[0].d, env.model
    kp, kd = default_gains(mujoco.MjModel.from_xml_path(str(Path(__file__).resolve().parents[1]
                                                             / "envs/robots/digit/digit.xml")))
    limit = env._limit
    target = env.action_spec.space.high[0].numpy().astype(float)  # far targets: some motors saturate
    q0, v0 = d.qpos[env.joint_qpos].copy(), d.qvel[env.joint_dof].copy()
    expect = np.clip(np.array(kp) * (target - q0) - np.array(kd) * v0, -limit, limit)
    d2 = mujoco.MjData(m)
    d2.qpos[:], d2.qvel[:], d2.ctrl[:] = d.qpos, d.qvel, target
    mujoco.mj_forward(m, d2)
    assert np.allclose(d2.actuator_force, expect, atol=1e-9)
    assert np.any(np.abs(expect) == limit)  # the clamp was exercised
    td["action"] = torch.as_tensor(target, dtype=torch.float32)[None]
    out = env.step(td)["next"]
    assert out["info", "saturated"].item() == np.sum(np.abs(d.actuator_force) >= limit - 1e-9)
    assert d.time == pytest.approx(30 * 0.001)


def test_reference_init_on_the_ground_at_random_phases():
    env = make_env("digit_e2e", num_worlds=6, init_qvel_std=0.0, init_qpos_std=0.0, slope_range_deg=(5.0, 5.0))
    env.set_seed(3)
    env.reset()
    assert len(set(np.round(env.phase, 6))) == 6
    q_ref = env.reference.at(env.phase)[0]
    for i, w in enumerate(env.worlds):
        gaps = [w.d.site_xpos[s][2] - w.ground_height(w.d.site_xpos[s][0]) for s in w.sole]
        assert min(gaps) == pytest.approx(0.0, abs=1e-9) and max(gaps) < 0.2
        assert np.allclose(w.d.qpos[env.joint_qpos], q_ref[i, env.joint_qpos], atol=1e-12)  # the reference's
        assert len(env._coupled) == 2  # tarsus = -knee per leg, read from the model's joint equalities
        for tarsus, knee, c0, c1, q0, q0_knee in env._coupled:  # restored (the recorded one holds to ~1e-3 rad)
            assert (c0, c1, q0, q0_knee) == (0.0, -1.0, 0.0, 0.0) and w.d.qpos[tarsus] == -w.d.qpos[knee]


def test_push_path_equals_the_single_call_path():
    """With a zero push the tick-by-tick path (taken while a push window is open) gives the same
    state as the one-call mj_step(nstep=30) path, to the bit."""
    states = []
    for push in (False, True):
        env = make_env("digit_e2e", num_worlds=1, slope_range_deg=(0.0, 0.0))
        env.set_seed(2)
        td = env.reset()
        if push:
            env.worlds[0].set_push(np.zeros(3), 0.0, 10.0)
        for _ in range(3):
            td["action"] = env.action_spec.space.low.clone() * 0.5 + env.action_spec.space.high * 0.5
            td = env.step(td)["next"]
        states.append((env.worlds[0].d.qpos.copy(), env.worlds[0].d.qvel.copy()))
    assert np.array_equal(states[0][0], states[1][0]) and np.array_equal(states[0][1], states[1][1])


def test_residual_action_at_zero_tracks_the_reference():
    env = make_env("digit_e2e", num_worlds=2, action_residual=True, action_half_range=0.3, slope_range_deg=(0.0, 0.0))
    env.set_seed(0)
    td = env.reset()
    phase = env.phase.copy()
    td["action"] = torch.zeros(2, 20)
    env.step(td)
    nxt = (phase + env.dt_hl / env.reference.cycle_duration()) % 1.0
    assert np.allclose([w.d.ctrl for w in env.worlds], env.reference.at(nxt)[0][:, env.joint_qpos], atol=1e-12)


DIGIT_SPEEDS = (-0.3, 0.0, 0.25, 0.5, 0.8)  # the per_speed settings' cycles (reference_gaits/ also has -0.5)


def test_reference_set_blends_the_per_speed_cycles():
    """The per-speed cycles walk increasing speeds; at a cycle's own speed the set is that cycle,
    between two it is their weighted mean at the same phase, outside it clamps; a one-cycle set
    is the single reference, bit for bit."""
    from envs.reference_gait import ReferenceSet, load_references  # noqa: PLC0415

    refs = load_references("digit", "", DIGIT_SPEEDS)
    sp = refs.speeds
    assert np.all(np.diff(sp) > 0) and sp[0] < -0.2 and sp[-1] > 0.75
    assert [g.speed_command for g in refs.gaits] == list(DIGIT_SPEEDS)
    phase = np.array([0.0, 0.3, 0.77])
    for k in (0, 3, 4):
        q, v = refs.at(phase, np.full(3, sp[k]))
        assert np.allclose(q, refs.gaits[k].at(phase)[0], atol=1e-12)
    mid = 0.25 * sp[2] + 0.75 * sp[3]
    q, _ = refs.at(phase, np.full(3, mid))
    assert np.allclose(q, 0.25 * refs.gaits[2].at(phase)[0] + 0.75 * refs.gaits[3].at(phase)[0], atol=1e-12)
    assert np.allclose(refs.at(phase, np.full(3, 5.0))[0], refs.gaits[4].at(phase)[0], atol=1e-12)
    assert refs.cycle_duration(np.array([mid]))[0] == pytest.approx(
        0.25 * refs.gaits[2].cycle_duration + 0.75 * refs.gaits[3].cycle_duration)
    one = load_references("digit")
    assert np.array_equal(one.at(phase)[0], load_reference("digit").at(phase)[0])
    assert one.cycle_duration() == load_reference("digit").cycle_duration
    with pytest.raises(ValueError, match="strictly increasing"):
        ReferenceSet((refs.gaits[3], refs.gaits[2]))
    with pytest.raises(FileNotFoundError, match=r"\+0\.60 m/s.*--speeds 0.6"):
        load_references("digit", "", (0.6,))
    with pytest.raises(ValueError, match="not both"):
        load_references("digit", "x.csv", (0.5,))


def test_backward_cycle_walks_the_replay_further_backward():
    """The SWEEP-range setting (pm1) trains on -1..1 m/s, no lateral command, on x4 servos, with the
    -0.5 m/s cycle (the fastest backward one the ALIP planner + TSID record without a fall): its zero
    residual walks further backward at a -1 m/s command than the per_speed set (which clamps at the
    -0.3 cycle), without a fall. Here 2 worlds x 4.5 s, seed 7, mean v_avg from 1.5 s; the
    constant-command check (5 worlds x 9 s, seed 900001) measured -0.31..-0.34 against -0.15 m/s."""
    import fig_sample_efficiency as fig  # noqa: PLC0415

    walked = {}
    for setting in ("residual_kp_x4_std_0.05_per_speed", "residual_kp_x4_std_0.05_per_speed_pm1"):
        kw, _ = fig._e2e_overrides("digit", setting)
        core = make_core("digit_e2e", num_worlds=2, speed_profile=((0.0, -1.0, 0.0),), episode_steps=150, **kw)
        core.seed_np(7)
        core.reset_np()
        v = []
        for _ in range(150):  # 4.5 s
            _, _, term, _, info = core.step_np(np.zeros((2, core.low.size)))
            assert not term.any()
            v.append(info["v_avg"][:, 0])
        walked[setting] = float(np.mean(v[50:]))  # from 1.5 s
        if setting.endswith("_pm1"):
            assert kw["speed_range"] == (-1.0, 1.0) and kw["speed_range_y"] == (0.0, 0.0)
            assert kw["reference_speeds"][0] == -0.5
            kp, kd = default_gains(load_model("digit")[0])
            assert np.allclose(kw["kp"], 4.0 * np.asarray(kp)) and np.allclose(kw["kd"], 4.0 * np.asarray(kd))
    assert walked["residual_kp_x4_std_0.05_per_speed"] > -0.2
    assert walked["residual_kp_x4_std_0.05_per_speed_pm1"] < -0.27


def test_speed_weighted_pm1_settings_pay_more_for_tracking():
    """The speed-weighted pm1 settings are pm1's env (range, cycles, x4 servos) with the reward
    weights (0.2, 0.2, 0.4, 0.2): the env's per-step reward for walking 0.5 m/s off the command then
    drops by more than a fully level torso can win back, where pm1's weights let orientation pay
    for it (speed width 0.5 m/s as the recipe trains)."""
    import fig_sample_efficiency as fig  # noqa: PLC0415

    pm1, _ = fig._e2e_overrides("digit", "residual_kp_x4_std_0.05_per_speed_pm1")
    cost = {}
    for std in (0.05, 0.02):
        name = f"residual_kp_x4_std_{std}_per_speed_pm1_speed_0.6"
        kw, got_std = fig._e2e_overrides("digit", name)
        assert got_std == std and {k: v for k, v in kw.items() if k != "reward_weights"} == pm1
    for std in (0.05, 0.01):  # the ramped pm1: pm1's env with the reference ramp, std as named
        kw, got_std = fig._e2e_overrides("digit", f"residual_kp_x4_std_{std}_per_speed_pm1_ramp")
        assert got_std == std and kw == {**pm1, "reference_speed_rate": 0.5}
    for name in ("residual_kp_x4_std_0.05_per_speed_pm1", "residual_kp_x4_std_0.05_per_speed_pm1_speed_0.6"):
        kw, _ = fig._e2e_overrides("digit", name)
        core = make_core("digit_e2e", num_worlds=2, speed_reward_scale=0.5, **kw)
        w = dict(zip(core.REWARD_TERMS, np.asarray(core.weights), strict=True))
        # r_vx from 1 to exp(-1) (a 0.5 m/s error) against r_orient from 0.77 (the replay's at -1 m/s) to 1
        cost[name] = w["r_vx"] * (1 - np.exp(-1.0)) - w["r_orient"] * (1 - 0.77)
    assert cost["residual_kp_x4_std_0.05_per_speed_pm1"] < 0.07
    assert cost["residual_kp_x4_std_0.05_per_speed_pm1_speed_0.6"] > 0.2


def test_rate_limited_reference_keeps_the_replay_up_through_a_command_step():
    """With reference_speed_rate 0 the per-speed reference switches cycles at the command's step and
    pm1's zero residual falls at 0 -> -0.5 m/s (4 of 5 worlds on the whole SWEEP); with 0.5 m/s^2 the
    reference's speed ramps (at most rate x dt per HL step), no world falls and it walks backward."""
    import fig_sample_efficiency as fig  # noqa: PLC0415

    kw, _ = fig._e2e_overrides("digit", "residual_kp_x4_std_0.05_per_speed_pm1")
    profile = ((0.0, 0.5, 0.0), (1.5, 0.0, 0.0), (3.0, -0.5, 0.0))
    fell, v_end = {}, {}
    for rate in (0.0, 0.5):
        falls, v = 0, []
        for seed in (7, 11):
            core = make_core("digit_e2e", num_worlds=3, speed_profile=profile, episode_steps=150,
                             reference_speed_rate=rate, **{**kw, "slope_range_deg": (0.0, 0.0)})
            core.seed_np(seed)
            core.reset_np()
            down = np.zeros(3, dtype=bool)
            v_ref = core.v_ref.copy()
            for _ in range(150):  # 4.5 s
                _, _, term, _, info = core.step_np(np.zeros((3, core.low.size)))
                down |= np.asarray(term, dtype=bool).reshape(-1)
                if rate > 0:
                    assert np.all(np.abs(core.v_ref - v_ref) <= rate * core.dt_hl + 1e-12)
                    v_ref = core.v_ref.copy()
                v.append(info["v_avg"][:, 0].copy())
            falls += int(down.sum())
        fell[rate], v_end[rate] = falls, np.mean(v[-20:])
    assert fell[0.0] >= 2 and fell[0.5] == 0
    assert v_end[0.5] < -0.2
    with pytest.raises(ValueError, match="reference_speed_rate must be"):
        make_core("digit_e2e", num_worlds=1, reference_speed_rate=-1.0)


def test_per_speed_references_follow_the_command():
    """digit_e2e with reference_speeds: the zero residual's PD targets are the blend at each
    world's command, and the phase advances by the blended cycle duration."""
    env = make_env("digit_e2e", num_worlds=3, action_residual=True, action_half_range=0.3,
                   slope_range_deg=(0.0, 0.0), speed_range=(-0.3, 1.0), speed_range_y=(0.0, 0.0),
                   speed_resample_prob=0.0, reference_speeds=DIGIT_SPEEDS)
    env.set_seed(0)
    td = env.reset()
    phase, v = env.phase.copy(), env.v_des[:, 0].copy()
    assert len(set(np.round(v, 6))) == 3  # three different commands
    td["action"] = torch.zeros(3, 20)
    env.step(td)
    nxt = (phase + env.dt_hl / env.reference.cycle_duration(v)) % 1.0
    assert np.allclose(env.phase, nxt, atol=1e-12)
    assert np.allclose([w.d.ctrl for w in env.worlds], env.reference.at(nxt, v)[0][:, env.joint_qpos], atol=1e-12)


@pytest.mark.parametrize("overrides,match", [
    (dict(kp=(1.0,) * 4, kd=(1.0,) * 4), "20 motors"),
    (dict(kp=(1.0,) * 20), "kp"),
    (dict(init="random"), "init must be one of"),
    (dict(speed_range_y=(0.5, -0.5)), "speed_range_y"),
    (dict(physics_dt=0.002), "physics_dt"),
    (dict(low_level="tsid"), "unknown SpatialEndToEndConfig keys"),
])
def test_bad_digit_end_to_end_config_rejected(overrides, match):
    with pytest.raises(ValueError, match=match):
        make_env("digit_e2e", **overrides)
