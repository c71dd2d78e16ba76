"""ID-QP low level: FL's solution when no inequality binds, the walking-core criteria under the
ALIP planner, limits that bind (torque, friction) and the solver fallback."""

import numpy as np
import pytest

from envs import make_env
from tsl_rl.control.fl import FeedbackLinearization
from tsl_rl.control.idqp import FLAT_FOOT_IDQP, IDQPConfig
from tsl_rl.metrics import speed_tracking
from tsl_rl.planners import alip_planner_for
from tsl_rl.rollout import rollout


class Recorder:
    """Wraps an LL controller; records raw torques and the modelled friction ratio per tick."""

    def __init__(self, ctrl):
        self.ctrl, self.raw, self.ratio, self.u, self.lam, self.fallback = ctrl, [], [], [], [], []

    def __getattr__(self, k):
        return getattr(self.ctrl, k)

    def control(self, world, stance, refs):  # the low-level interface (tsl_rl/control/interface.py)
        u, sat = self.ctrl.control(world, stance, refs)
        n = np.array([world.normal[0], world.normal[2]])
        lam = self.ctrl.last_lambda[:2]  # force (x, z); flat feet append the moment
        self.ratio.append(abs(np.array([n[1], -n[0]]) @ lam) / max(n @ lam, 1e-9))
        self.raw.append(np.abs(self.ctrl.last_raw).max())
        self.u.append(np.abs(u).max())
        self.lam.append(self.ctrl.last_lambda.copy())
        self.fallback.append(self.ctrl.last_fallback)
        return u, sat


@pytest.mark.parametrize("robot", ["rabbit", "walker2d"])
def test_equals_fl_when_no_inequality_binds(robot):
    """The same contact model as FL (a point force; no cop_constraint), so without binding limits
    the same torques."""
    env = make_env(robot, num_worlds=1, low_level="idqp", speed_range=(0.3, 0.3), speed_resample_prob=0.0)
    fl = FeedbackLinearization(env.model, env.task, env.cfg.fl)
    td, planner = env.reset(), alip_planner_for(env)
    w, g = env.worlds[0], env.gaits[0]
    for _ in range(30):
        td = env.step(planner(td))["next"]
        y, yd, ydd = g.advance(0.0)
        u_qp, _ = env.controller(w.d, g.stance, w.normal, y, yd, ydd)
        fl(w.d, g.stance, w.normal, y, yd, ydd)
        assert np.abs(fl.last_raw).max() < 0.9 * min(env.task.torque_limit)
        assert np.allclose(u_qp, fl.last_raw, atol=0.05), np.abs(u_qp - fl.last_raw).max()  # N m
        assert np.allclose(env.controller.last_lambda, fl.last_lambda, atol=0.5)  # N
    assert env.controller.n_fallbacks == 0


def test_flat_foot_cop_stays_on_the_sole():
    """Walker2D's flat feet with cop_constraint: the contact moment is a decision variable, its centre of pressure
    bounded to the sole; the modelled CoP reaches the bound (the limit binds) and never passes it."""
    qp = IDQPConfig(cop_constraint=True, max_iter=300, eps_abs=1e-5, eps_rel=1e-5)
    env = make_env("walker2d", num_worlds=1, low_level="idqp", speed_range=(0.3, 0.3), speed_resample_prob=0.0,
                   idqp=qp)
    ctrl = env.controller
    env.controller = rec = Recorder(ctrl)
    cop = []
    td, planner = env.reset(), alip_planner_for(env)
    for _ in range(100):
        td = env.step(planner(td))["next"]
    assert ctrl.nc == 3 and len(rec.lam) == 3000
    cop = [abs(lam[2]) / lam[1] for lam, fb in zip(rec.lam, rec.fallback, strict=True) if not fb]
    assert len(cop) > 2990 and max(cop) <= ctrl.cop * (1 + 1e-4) and max(cop) > 0.99 * ctrl.cop
    assert ctrl.n_fallbacks <= 0.001 * ctrl.n_solves
    assert not bool(td["terminated"].any())


@pytest.mark.parametrize("robot,speed", [("rabbit", -0.5), ("rabbit", 0.0), ("rabbit", 0.5),
                                         ("walker2d", -0.5), ("walker2d", 0.0), ("walker2d", 0.5)])
def test_idqp_walks_under_alip(robot, speed):
    env = make_env(robot, num_worlds=2, low_level="idqp", speed_range=(speed, speed), speed_resample_prob=0.0)
    logs = rollout(env, alip_planner_for(env), 300, seed=0)
    assert len(logs["done"]) == 300 and not logs["terminated"].any()
    assert np.all(logs["info/step_count"][-1] >= 15)
    assert logs["info/non_foot_contact"].sum() == 0
    assert np.all(logs["info/slip"][-1] < 0.010)
    err = speed_tracking(logs, env.dt_hl, env.window, 0.0, speed)["mean_abs_err"]
    assert np.all(err < 0.05), err
    ticks = 300 * env.cfg.episode.ticks_per_step * env.cfg.num_worlds
    assert logs["info/ll_fallback"].sum() < 1e-3 * ticks


@pytest.mark.parametrize("robot,speed", [("walker2d", -0.5), ("walker2d", 0.5), ("rabbit", -0.5)])
def test_flat_foot_idqp_walks_under_alip(robot, speed):
    """The one formulation for both acceptance items (FLAT_FOOT_IDQP, ALIP integral gain 0.3):
    the walking-core criteria under the ALIP planner (the FL-policy half is in test_slow.py)."""
    env = make_env(robot, num_worlds=2, low_level="idqp", idqp=FLAT_FOOT_IDQP, speed_range=(speed, speed),
                   speed_resample_prob=0.0)
    logs = rollout(env, alip_planner_for(env, integral_gain=0.3), 300, seed=0)
    assert not logs["terminated"].any() and logs["info/non_foot_contact"].sum() == 0
    err = speed_tracking(logs, env.dt_hl, env.window, 0.0, speed)["mean_abs_err"]
    assert np.all(err < 0.05), err
    assert logs["info/ll_fallback"].sum() < 1e-3 * 300 * env.cfg.episode.ticks_per_step * env.cfg.num_worlds


def _alip_run(low_level, speed, **kw):
    env = make_env("rabbit", num_worlds=1, low_level=low_level, speed_range=(speed, speed),
                   speed_resample_prob=0.0, **kw)
    rec = Recorder(env.controller)
    env.controller = rec
    logs = rollout(env, alip_planner_for(env), 300, seed=1)
    return logs, rec, env


def test_torque_limit_binds():
    """RABBIT at 1 m/s: FL asks for more than the 150 N m limit (and is clipped); ID-QP plans
    within it; both walk."""
    fl_logs, fl, env = _alip_run("reference", 1.0)
    qp_logs, qp, _ = _alip_run("idqp", 1.0)
    limit = max(env.task.torque_limit)
    assert max(fl.raw) > limit
    assert max(qp.u) <= limit + 1e-9 and max(qp.raw) <= limit + 1e-9
    assert len(qp_logs["done"]) == 300 and not qp_logs["terminated"].any()
    assert qp_logs["info/saturated"].sum() > 0  # the bound was active


def test_friction_limit_binds():
    """RABBIT at 0.5 m/s on mu = 0.18: FL's contact forces leave the cone and it slips and falls;
    ID-QP keeps them in it (with its 0.9 margin) and walks."""
    mu = 0.18
    fl_logs, fl, _ = _alip_run("reference", 0.5, ground_friction=mu)
    qp_logs, qp, _ = _alip_run("idqp", 0.5, ground_friction=mu)
    assert max(fl.ratio) > mu and fl_logs["terminated"].any()
    assert max(qp.ratio) <= 0.9 * mu + 1e-6
    assert len(qp_logs["done"]) == 300 and not qp_logs["terminated"].any()
    assert np.all(qp_logs["info/slip"][-1] < 0.05)


@pytest.mark.fault("idqp_failure", note="least normal force 1e5 N: every tick infeasible")
def test_failed_solve_falls_back_and_is_counted():
    """An infeasible QP (least normal force far above the weight) never raises: every tick uses
    the clipped FL torque and is counted."""
    env = make_env("rabbit", num_worlds=1, low_level="idqp", speed_range=(0.3, 0.3), speed_resample_prob=0.0,
                   idqp=IDQPConfig(f_min=1e5))
    logs = rollout(env, alip_planner_for(env), 10, seed=0)
    assert logs["info/ll_fallback"].sum() == 10 * env.cfg.episode.ticks_per_step
    assert env.controller.n_fallbacks == env.controller.n_solves > 0
    assert np.all(np.abs(logs["action"]) < 10) and not logs["terminated"].any()


@pytest.mark.fault("bad_config")
def test_bad_config_is_rejected():
    with pytest.raises(ValueError, match="friction_margin"):
        IDQPConfig(friction_margin=1.5)
    with pytest.raises(ValueError, match="torque_scale"):
        IDQPConfig(torque_scale=0.0)
    with pytest.raises(ValueError, match="low_level"):
        make_env("rabbit", num_worlds=1, low_level="qp")
    with pytest.raises(ValueError, match="output_weights"):
        make_env("rabbit", num_worlds=1, low_level="idqp", idqp=IDQPConfig(output_weights=(1.0,)))
    with pytest.raises(ValueError, match="ground_friction"):
        make_env("rabbit", num_worlds=1, ground_friction=-1.0)
