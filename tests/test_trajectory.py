"""Trajectory dumps (envs/trajectory.py): complete, consistent per-tick records."""

import mujoco
import numpy as np
import pytest

from envs import make_env
from envs.trajectory import TrajectoryRecorder, load
from tsl_rl.planners import alip3d_planner_for, alip_planner_for
from tsl_rl.rollout import rollout


def test_planar_dump_replays_and_tracks(tmp_path):
    env = make_env("rabbit", num_worlds=2, low_level="reference", speed_range=(0.5, 0.5), speed_resample_prob=0.0)
    rec = TrajectoryRecorder(env)
    logs = rollout(env, alip_planner_for(env), 10, seed=0)
    cols, schema = load(rec.save(tmp_path / "rabbit.npz", logs))
    assert schema["outputs"] == ["torso_pitch", "base_height", "swing_x", "swing_z"]
    assert cols["tick/qpos"].shape == (2 * 10 * 30, env.model.nq) and cols["tick/y"].shape == (600, 4)
    assert cols["hl/observation"].shape == (10, 2, 9)
    assert set(np.unique(cols["tick/world"])) == {0, 1} and cols["tick/contact"].max() == 1.0
    # outputs follow their references (the FL low level tracks them)
    assert np.abs(cols["tick/y"][:, 1] - cols["tick/y_ref"][:, 1]).mean() < 0.01
    # the dump is the whole story: world 0's torques replayed from its first state give its states
    w0 = cols["tick/world"] == 0
    q, v, tau = cols["tick/qpos"][w0], cols["tick/qvel"][w0], cols["tick/tau"][w0]
    m = env.model
    d = mujoco.MjData(m)
    d.mocap_quat[:] = env.worlds[0].d.mocap_quat
    d.qpos[:], d.qvel[:] = q[0], v[0]
    mujoco.mj_forward(m, d)
    for k in range(len(tau) - 1):
        d.ctrl[:] = tau[k]
        mujoco.mj_step(m, d)
        assert np.abs(d.qpos - q[k + 1]).max() < 1e-9, k


def test_digit_dump(tmp_path):
    env = make_env("digit", num_worlds=1, speed_profile=((0.0, 0.4, 0.0),), slope_range_deg=(0.0, 0.0))
    rec = TrajectoryRecorder(env)
    logs = rollout(env, alip3d_planner_for(env), 5, seed=0)
    cols, schema = load(rec.save(tmp_path / "digit.npz", logs))
    assert cols["tick/y"].shape == (150, 7) and cols["tick/tau"].shape == (150, 20)
    assert schema["env"] == "SpatialEnv" and len(schema["actuators"]) == 20
    assert np.abs(cols["tick/y"][:, 3] - cols["tick/y_ref"][:, 3]).max() < 0.05  # base height tracked
    assert np.all(cols["tick/contact"][:, 0] == 1.0)  # the left foot stands during the first step


def test_fast_low_level_cannot_be_recorded():
    with pytest.raises(ValueError, match="low_level='reference'"):
        TrajectoryRecorder(make_env("rabbit", num_worlds=1))


def test_evaluate_policy_dump(tmp_path):
    from pathlib import Path  # noqa: PLC0415

    root = Path(__file__).resolve().parents[1]
    import evaluate_policy  # noqa: PLC0415

    ck = root / "results/rabbit_ppo/checkpoint_iter525.pt"
    s = evaluate_policy.main(evaluate_policy.Config(checkpoint=ck, robot="rabbit", worlds=1, dump=True, out=tmp_path))
    cols, schema = load(s["trajectory"])
    steps = cols["hl/observation"].shape[0]
    assert cols["tick/tau"].shape[0] == steps * schema["ticks_per_step"] and s["falls"] == 0
