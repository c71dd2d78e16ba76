"""The compiled Digit low level (tsl_rl/control/fast_tsid.py) against the Python TSID, its oracle:
rigid-body terms, torques on recorded walking ticks, whole rollouts, counters and bad input."""

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from envs import make_env
from tsl_rl.control import fast_tsid
from tsl_rl.control import tsid as T
from tsl_rl.control.fast_tsid import FastTSID
from tsl_rl.planners import alip3d_planner_for

pytestmark = pytest.mark.skipif(not fast_tsid.available(), reason="_fasttsid not built")
QP_SOLVERS = ["proxqp", "eiquadprog"]  # TSIDConfig.compiled_qp


def _env(low_level, vx=0.5, vy=0.0, slope=0.0, worlds=1, **kw):
    env = make_env("digit", num_worlds=worlds, speed_profile=((0.0, vx, vy),), slope_range_deg=(slope, slope),
                   low_level=low_level, **kw)
    env.set_seed(0)
    return env


@pytest.fixture(scope="module")
def walking_ticks():
    """(q, v, stance, targets, tau, fallback) of every Python TSID call over 70 HL steps (2,100
    ticks, ~5 touchdowns) of the ALIP planner at 0.5 m/s."""
    env = _env("python")
    rec, orig = [], T.TaskSpaceID.__call__

    def record(self, q, v, stance, targets):
        tau, sat = orig(self, q, v, stance, targets)
        rec.append((q.copy(), v.copy(), stance, targets, tau.copy(), self.last_fallback))
        return tau, sat

    planner, td = alip3d_planner_for(env), env.reset()
    T.TaskSpaceID.__call__ = record
    try:
        for _ in range(70):
            td = env.step(planner(td))["next"]
    finally:
        T.TaskSpaceID.__call__ = orig
    return env, rec


def test_compiled_model_has_the_twins_mass_matrix_and_bias(walking_ticks):
    env, rec = walking_ticks
    fast = FastTSID(env.controller)
    model, data = env.controller.twin.model, env.controller.twin.data
    rng = np.random.default_rng(0)
    for q, v, *_ in rec[::500]:
        q, v = q.copy(), v + rng.standard_normal(len(v))
        q[7:] += 0.2 * rng.standard_normal(len(q) - 7)
        M, h = fast.terms(q, v)
        M0 = pin.crba(model, data, q)
        M0 = np.triu(M0) + np.triu(M0, 1).T
        assert np.abs(M - M0).max() < 1e-10
        assert np.abs(h - pin.nonLinearEffects(model, data, q, v)).max() < 1e-10


def _with_qp(controller, qp):
    """A FastTSID of the Python `controller` with QP solver `qp` (TSIDConfig.compiled_qp)."""
    cfg = controller.cfg
    controller.cfg = dataclasses.replace(cfg, compiled_qp=qp)
    try:
        return FastTSID(controller)
    finally:
        controller.cfg = cfg


@pytest.mark.parametrize("qp", QP_SOLVERS)
def test_compiled_torques_equal_python_on_walking_ticks(walking_ticks, qp):
    """Acceptance: >= 2,000 recorded ticks (every 50th after a fresh setup, the rest warm-started
    as in a rollout; eiquadprog keeps no state between ticks): median |dtau| <= 0.01 N m, max <=
    0.5 N m. Measured (2026-12-22): median 6e-7 / 3e-7 N m, max 0.106 N m for both."""
    env, rec = walking_ticks
    assert len(rec) >= 2000 and not any(r[5] for r in rec)
    fast = _with_qp(env.controller, qp)
    assert fast.qp_solver == qp
    err, fresh = [], 0
    for k, (q, v, stance, targets, tau, _) in enumerate(rec):
        if k % 50 == 0:
            fast.reset()
        tau_c, _ = fast(q, v, stance, targets)
        fresh += fast.last_fresh
        err.append(np.abs(tau_c - tau).max())
    err = np.array(err)
    assert fresh >= 2000 // 50 and fast.n_fallbacks == 0
    assert np.median(err) <= 0.01 and err.max() <= 0.5, (np.median(err), err.max())


@pytest.mark.parametrize("qp", QP_SOLVERS)
def test_compiled_rollout_follows_the_python_one(qp):
    """The whole HL step in C++ walks the same episode as the Python loop (3 s at 0.5 m/s)."""
    base = {}
    for ll in ("python", "compiled"):
        env = _env(ll, tsid={"compiled_qp": qp})
        planner, td = alip3d_planner_for(env), env.reset()
        for _ in range(100):
            td = env.step(planner(td))["next"]
        assert not td["terminated"].any()
        base[ll] = td["info", "base_pos"][0].numpy()
        steps = int(td["info", "step_count"][0, 0])
    assert np.abs(base["python"] - base["compiled"]).max() < 1e-4 and steps >= 6


@pytest.mark.parametrize("qp", QP_SOLVERS)
def test_compiled_counters_and_bad_input(qp):
    env = _env("compiled", tsid={"compiled_qp": qp})
    env.reset()
    fast = env.controller
    assert isinstance(fast, FastTSID) and fast.qp_solver == qp
    w = env.worlds[0]
    q, v = w.state()
    targets = T.TSIDTargets(torso_rpy=np.zeros(3), base_height=0.9)
    tau, _ = fast(q, v, "double", targets)
    assert not fast.last_fallback and np.all(np.isfinite(tau))
    # a non-finite state: zero torque, counted as a fallback, no exception
    n0 = fast.n_fallbacks
    tau, sat = fast(np.full_like(q, np.nan), v, "left", targets)
    assert fast.last_fallback and fast.n_fallbacks == n0 + 1 and not tau.any() and not sat
    # a QP that cannot be solved (non-finite references): the PD fallback, after a fresh ProxQP
    # setup (eiquadprog keeps no solver state, so it gets no retry)
    bad = T.TSIDTargets(torso_rpy=np.array([np.nan, 0.0, 0.0]), base_height=0.9)
    r0 = fast.n_resetups
    tau, _ = fast(q, v, "double", bad)
    assert fast.last_fallback and fast.n_fallbacks == n0 + 2
    assert fast.n_resetups == r0 + (1 if qp == "proxqp" else 0)
    assert np.all(np.isfinite(tau)) and np.all(np.abs(tau) <= fast.limit)
    with pytest.raises(ValueError, match="stance"):
        fast(q, v, "hopping", targets)
    # the solver recovers on the next solvable QP
    tau, _ = fast(q, v, "double", targets)
    assert not fast.last_fallback and np.all(np.isfinite(tau))


def test_compiled_qp_solver_is_checked():
    with pytest.raises(ValueError, match="compiled_qp must be one of.*'osqp'"):
        T.TSIDConfig(compiled_qp="osqp")
    with pytest.raises(ValueError, match="unknown TSIDConfig keys \\['qp'\\]"):
        make_env("digit", num_worlds=1, tsid={"qp": "eiquadprog"})


def test_compiled_env_divergence_goes_down_the_sim_failure_path():
    env = _env("compiled", worlds=2)
    planner, td = alip3d_planner_for(env), env.reset()
    for k in range(6):
        if k == 3:
            env.worlds[1].d.qvel[:] = np.nan
        out, td = env.step_and_maybe_reset(planner(td))
        nxt = out["next"]
        if k == 3:
            assert nxt["info", "sim_failure"].view(-1).tolist() == [0.0, 1.0]
            assert nxt["truncated"].view(-1).tolist() == [False, True]
        assert np.isfinite(nxt["observation"].numpy()).all()
    assert env.sim_failures == 1


def test_compiled_actuation_delay_matches_python():
    """The randomized actuation delay (a torque queue per world) in C++ and in Python."""
    from envs.randomization import RandomizationConfig  # noqa: PLC0415

    rc = RandomizationConfig(enabled=True, mass_scale=(1.0, 1.0), com_offset=0.0, damping_scale=(1.0, 1.0),
                             friction_scale=(1.0, 1.0), torque_scale=(1.0, 1.0), delay_ticks=(3, 3))
    base = {}
    for ll in ("python", "compiled"):
        env = _env(ll, randomization=rc)
        planner, td = alip3d_planner_for(env), env.reset()
        for _ in range(20):
            td = env.step(planner(td))["next"]
        base[ll] = td["info", "base_pos"][0].numpy()
    assert np.abs(base["python"] - base["compiled"]).max() < 1e-4
    with pytest.raises(ValueError, match="delay"):
        make_env("digit", num_worlds=1, randomization=RandomizationConfig(enabled=True, delay_ticks=(0, 40)))


def test_height_follows_slope_in_cpp_as_in_python_and_walks_downhill():
    """GaitConfig.height_follows_slope: the base height reference above the ground under the base.
    The compiled HL step follows the Python loop with it on -10 deg; with it the ALIP planner
    walks 1 m/s down -10 deg for 7.5 s (held above the stance contact, every touchdown adds angular
    momentum and the run-away falls after 6.7 s), and the flag changes nothing on flat ground."""
    gait = {"height_follows_slope": True}
    base = {}
    for ll in ("python", "compiled"):
        env = _env(ll, vx=1.0, slope=-10.0, gait=gait, upright_start=True)
        planner, td = alip3d_planner_for(env), env.reset()
        for _ in range(40):
            td = env.step(planner(td))["next"]
        base[ll] = td["info", "base_pos"][0].numpy()
    assert np.abs(base["python"] - base["compiled"]).max() < 1e-4
    for follows in (True, False):
        env = _env("compiled", vx=1.0, slope=-10.0, upright_start=True, gait={"height_follows_slope": follows})
        planner, td = alip3d_planner_for(env), env.reset()
        fell = False
        for _ in range(250):
            td = env.step(planner(td))["next"]
            fell |= bool(td["terminated"].any())
            if fell:
                break
        assert fell != follows
        if follows:
            assert float(env.info["v_avg"][0, 0]) == pytest.approx(1.0, abs=0.1)
    flat = []
    for follows in (True, False):
        env = _env("compiled", gait={"height_follows_slope": follows})
        planner, td = alip3d_planner_for(env), env.reset()
        for _ in range(20):
            td = env.step(planner(td))["next"]
        flat.append(td["info", "base_pos"][0].numpy())
    assert np.array_equal(flat[0], flat[1])


@pytest.mark.parametrize("qp", QP_SOLVERS)
def test_compiled_per_tick_path_keeps_each_worlds_solvers(qp):
    """With a per-tick hook (recorders), the compiled TSID runs in the Python tick loop through
    the low-level interface (tsl_rl/control/interface.py), which passes each world's index (its
    solvers): two worlds walking different commands step as they do in the C++ HL step."""
    base = {}
    for per_tick in (False, True):
        env = make_env("digit", num_worlds=2, speed_range=(-0.3, 0.8), speed_resample_prob=0.0,
                       slope_range_deg=(0.0, 0.0), tsid={"compiled_qp": qp})
        env.set_seed(2)
        if per_tick:
            for w in env.worlds:
                w.on_step = lambda d: None
        planner, td = alip3d_planner_for(env), env.reset()
        for _ in range(40):
            assert env._compiled_step(0) is not per_tick
            td = env.step(planner(td))["next"]
        assert not td["terminated"].any()
        base[per_tick] = td["info", "base_pos"].numpy()
    assert abs(base[False][0, 0] - base[False][1, 0]) > 0.05  # the worlds walk apart
    assert np.abs(base[False] - base[True]).max() < 1e-4
