"""Digit: the MJCF built from constants, its pinocchio twin, and TSID standing."""

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from envs.robots.digit import constants as C
from envs.robots.digit.model import XML_PATH, build_xml, four_bar_tarsus, load_digit, make_tsid, nominal_qpos
from envs.world3d import SpatialWorld
from tsl_rl.control.pin_model import PinTwin
from tsl_rl.control.tsid import TSIDConfig, TSIDTargets


@pytest.fixture(scope="module")
def model():
    return load_digit()


@pytest.fixture(scope="module")
def twin():
    return PinTwin(XML_PATH)


def test_committed_xml_is_what_the_builder_writes():
    assert XML_PATH.read_text() == build_xml(), "run `python -m envs.robots.digit.model` and commit digit.xml"


def test_mass_motors_and_limits(model):
    assert abs(model.body_subtreemass[model.body("torso").id] - 47.93) < 1.0
    assert abs(model.body_subtreemass[model.body("torso").id] - C.ROBOT.total_mass) < 0.01
    assert model.nu == 20 and model.nv == 28
    published = {"hip_roll": 126.68, "hip_yaw": 79.18, "hip_pitch": 216.93, "knee": 231.32,
                 "shoulder_roll": 126.68, "shoulder_pitch": 126.68, "shoulder_yaw": 79.18, "elbow": 126.68}
    for side in "lr":
        for motor, limit in published.items():
            assert model.actuator(f"{motor}_{side}").ctrlrange[1] == pytest.approx(limit)
        # toe box = the pure-pitch / pure-roll capability of the two 41.98 N m toe motors
        J = np.array(C.TOE_MOTOR_MAP)
        for k, toe in enumerate(("toe_pitch", "toe_roll")):
            unit = np.zeros(2)
            unit[k] = 1.0
            pure = C.TOE_MOTOR_LIMIT / np.abs(J.T @ unit).max()
            assert model.actuator(f"{toe}_{side}").ctrlrange[1] == pytest.approx(pure, rel=0.01)
    assert model.opt.timestep == 0.001


def test_nominal_pose_stands_at_the_published_height(model):
    d = mujoco.MjData(model)
    d.qpos[:] = nominal_qpos(model)
    mujoco.mj_forward(model, d)
    soles = [d.site_xpos[model.site(s).id] for s in C.ROBOT.foot_sites]
    # base 1.00 m in the Agility pose with its spring deflections; rigid springs here: 4.4 mm higher soles
    base = 1.0 - min(s[2] for s in soles)
    assert abs(base - C.ROBOT.nominal_base_height) < 0.006
    for s, y in zip(soles, (0.131, -0.131), strict=True):
        assert s[1] == pytest.approx(y, abs=0.002)
    for site in C.ROBOT.foot_sites:  # soles flat (normal within 2 deg of up), x forward
        R = d.site_xmat[model.site(site).id].reshape(3, 3)
        assert R[2, 2] > np.cos(np.radians(2.0)) and R[0, 0] > 0.99
    com = d.subtree_com[model.body("torso").id]
    assert com[2] - (1.0 - base) == pytest.approx(0.956, abs=0.005)


@pytest.mark.parametrize("side", ["l", "r"])
def test_tarsus_follows_knee_as_the_four_bar_dictates(model, side):
    """The reduced model's tarsus = -knee against the rigid achilles rod of the Agility linkage:
    within 0.05 deg over the knee's range; and the simulated equality holds it."""
    d = mujoco.MjData(model)
    sign = 1.0 if side == "l" else -1.0
    knee_adr = model.jnt_qposadr[model.joint(f"knee_{side}").id]
    errors = []
    for knee in np.radians(np.linspace(-60.0, 58.0, 12)):
        d.qpos[:] = model.qpos0
        d.qpos[knee_adr] = sign * knee
        errors.append(four_bar_tarsus(model, d, side) + sign * knee)
    assert np.degrees(np.max(np.abs(errors))) < 0.05
    w = SpatialWorld("digit", model)
    w.stand()
    for _ in range(200):  # no control: the robot sags and the knees move
        w.step(np.zeros(model.nu))
    tarsus = w.d.qpos[model.jnt_qposadr[model.joint(f"tarsus_{side}").id]]
    assert abs(tarsus + w.d.qpos[knee_adr]) < 2e-3


def test_pinocchio_twin_agrees_with_mujoco(model, twin):
    d = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    for _ in range(4):
        q = nominal_qpos(model)
        q[:3] += rng.normal(0, 0.1, 3)
        quat = rng.normal(size=4)
        q[3:7] = quat / np.linalg.norm(quat)
        q[7:] = rng.uniform(model.jnt_range[1:, 0], model.jnt_range[1:, 1])
        d.qpos[:], d.qvel[:] = q, rng.normal(size=model.nv)
        mujoco.mj_forward(model, d)
        qp, vp = twin.state_from_mujoco(d.qpos, d.qvel)
        T = twin.mujoco_velocity_map(qp, model.nv)
        M = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, d, M)
        Mp = pin.crba(twin.model, twin.data, qp)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        assert np.allclose(T.T @ M @ T, Mp, atol=1e-10)
        pin.centerOfMass(twin.model, twin.data, qp)
        assert np.allclose(twin.data.com[0], d.subtree_com[model.body("torso").id], atol=1e-12)
        pin.computeJointJacobians(twin.model, twin.data, qp)
        pin.updateFramePlacements(twin.model, twin.data)
        for site in C.ROBOT.foot_sites + ("base",):
            fid = twin.frame_id(site)
            Jp = pin.getFrameJacobian(twin.model, twin.data, fid, pin.LOCAL_WORLD_ALIGNED)
            jp, jr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
            mujoco.mj_jacSite(model, d, jp, jr, model.site(site).id)
            assert np.allclose(np.vstack([jp, jr]) @ T, Jp, atol=1e-12)
            assert np.allclose(twin.data.oMf[fid].translation, d.site_xpos[model.site(site).id], atol=1e-12)
        # bias forces (gravity, Coriolis; MuJoCo's in the twin's coordinates: + M Tdot v)
        Tdv = np.zeros(model.nv)
        Tdv[:3] = T[:3, :3] @ np.cross(vp[3:6], vp[:3])
        h = pin.nonLinearEffects(twin.model, twin.data, qp, vp)
        assert np.allclose(T.T @ (d.qfrc_bias + M @ Tdv), h, atol=1e-9)
        # coupling constraint rows = MuJoCo's equality rows
        eq = d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        assert eq.sum() == 2
        assert np.allclose(d.efc_J.reshape(d.nefc, model.nv)[eq] @ T, twin.J_eq, atol=1e-12)
    assert np.allclose(twin.J_eq @ twin.G, 0.0)


def test_tsid_stands_ten_seconds_and_recovers_from_a_push(model, twin):
    w = SpatialWorld("digit", model, twin)
    w.stand()
    ctl = make_tsid(model, twin, TSIDConfig(), w.state()[0])
    z0, com0 = w.d.qpos[2], w.com()[:2]
    targets = TSIDTargets(torso_rpy=np.zeros(3), base_height=z0, com_xy=com0)
    w.set_push([20.0, 0.0, 0.0], start=3.0, duration=0.2)  # N at the torso, s
    peak = 0.0
    for k in range(int(10.0 / w.dt)):
        tau, _ = ctl(*w.state(), "double", targets)
        w.step(tau)
        peak = max(peak, np.linalg.norm(w.com()[:2] - com0))
        if k * w.dt > 0.1:  # after the soles (1.5 deg off flat in the nominal pose) settled
            assert w.foot_force(0) > 20 and w.foot_force(1) > 20, k  # both feet stay loaded
    assert ctl.n_fallbacks == 0
    assert w.foot_force(0) + w.foot_force(1) == pytest.approx(w.mass * 9.80665, rel=0.02)
    assert 1e-3 < peak < 0.05  # the push moved the CoM, and it came back
    assert np.linalg.norm(w.com()[:2] - com0) < 2e-3 and abs(w.d.qpos[2] - z0) < 2e-3


def test_tsid_retries_a_failed_updated_solver_fresh_before_the_fallback(model, twin):
    """An updated piqp solver that fails on a tick (as one did after 547 ALIP-walk ticks, max
    iterations; the same QP solved fresh in 17) is set up fresh on that QP: the torques are the
    fresh solve's, not the PD fallback's. A fresh solver that fails still falls back."""
    import piqp  # noqa: PLC0415

    w = SpatialWorld("digit", model, twin)
    w.stand()
    targets = TSIDTargets(torso_rpy=np.zeros(3), base_height=w.d.qpos[2], com_xy=w.com()[:2])
    q, v = w.state()

    class Failing:  # a solver whose next solve fails, as piqp's PIQP_MAX_ITER_REACHED
        def __init__(self, inner):
            self.inner = inner

        def update(self, **kw):
            self.inner.update(**kw)

        def solve(self):
            return piqp.PIQP_MAX_ITER_REACHED

    ctl = make_tsid(model, twin, TSIDConfig(), q)
    ctl(q, v, "double", targets)
    ctl.solvers["double"] = Failing(ctl.solvers["double"])
    tau, _ = ctl(q, v, "double", targets)
    fresh = make_tsid(model, twin, TSIDConfig(), q)
    tau_fresh, _ = fresh(q, v, "double", targets)
    assert ctl.n_resetups == 1 and ctl.n_fallbacks == 0 and not ctl.last_fallback
    np.testing.assert_allclose(tau, tau_fresh, atol=1e-9)
    assert not isinstance(ctl.solvers["double"], Failing)
    orig = piqp.DenseSolver.solve
    try:  # every solve fails: one fresh try, then the fallback
        piqp.DenseSolver.solve = lambda self: piqp.PIQP_MAX_ITER_REACHED
    except TypeError:  # a pybind class may refuse the patch: the first half stands alone
        pytest.skip("piqp.DenseSolver.solve cannot be patched")
    try:
        tau, _ = ctl(q, v, "double", targets)
    finally:
        piqp.DenseSolver.solve = orig
    assert ctl.n_resetups == 2 and ctl.n_fallbacks == 1 and ctl.last_fallback and np.all(np.isfinite(tau))


def _walk(vx, vy, seconds=9.0, slope_deg=0.0, qp="proxqp"):
    from envs import make_env  # noqa: PLC0415
    from tsl_rl.planners import alip3d_planner_for  # noqa: PLC0415

    env = make_env("digit", num_worlds=1, speed_profile=((0.0, vx, vy),), slope_range_deg=(slope_deg, slope_deg),
                   tsid={"compiled_qp": qp})
    planner = alip3d_planner_for(env)
    env.set_seed(0)
    td = env.reset()
    base, gap, steps = [], [], int(round(seconds / env.dt_hl))
    for _ in range(steps):
        td = env.step(planner(td))["next"]
        assert not td["terminated"].any()
        base.append(td["info", "base_pos"][0].numpy().astype(float))
        w = env.worlds[0]
        gap.append(w.sole_pos(0)[1] - w.sole_pos(1)[1])
        stance = int(td["info", "stance"][0, 0])
        sign = -1.0 if stance == 1 else 1.0  # mirrored observation of the right stance
        # the last TSID solve's stance wrench respects the single-support cone and CoP bounds
        ctl, cfg = env.controller, env.cfg.tsid
        R = w.d.site_xmat[w.sole[stance]].reshape(3, 3)
        f, m = R.T @ ctl.last_wrench[6 * stance:6 * stance + 3], R.T @ ctl.last_wrench[6 * stance + 3:6 * stance + 6]
        if not ctl.last_fallback:
            (cx, cy), mu = cfg.single_support_cop, cfg.friction_margin * cfg.mu
            tol = 1e-3 * f[2] + 1e-4
            assert f[2] >= cfg.f_min - tol and np.all(np.abs(f[:2]) <= mu * f[2] + tol)
            assert abs(m[0]) <= cy * f[2] + tol and abs(m[1]) <= cx * f[2] + tol
        obs, rel = td["observation"][0].numpy(), td["info", "com_rel"][0].numpy()
        assert obs[1] == pytest.approx(sign * rel[1], abs=1e-5) and obs[0] == pytest.approx(rel[0], abs=1e-5)
        assert obs[7] == pytest.approx(sign * vy, abs=1e-6)
    return env, td, np.array(base), np.array(gap)


QP_SOLVERS = ["proxqp", "eiquadprog"]  # the compiled TSID's QP solvers (TSIDConfig.compiled_qp)


@pytest.mark.parametrize("qp", QP_SOLVERS)
@pytest.mark.parametrize("vx,vy", [(0.5, 0.0), (0.8, 0.0), (0.0, 0.3), (-0.3, 0.0)])
def test_alip_planner_walks_digit_nine_seconds(vx, vy, qp):
    """Acceptance: 9 s without a fall, |v_avg - v_d| < 0.15 m/s over the last 5 s, legs never cross."""
    env, td, base, gap = _walk(vx, vy, qp=qp)
    k = int(round(5.0 / env.dt_hl))
    v = (base[-1, :2] - base[-1 - k, :2]) / (k * env.dt_hl)
    assert np.linalg.norm(v - np.array([vx, vy])) < 0.15, v
    assert int(td["info", "step_count"][0, 0]) >= 18  # ~0.4 s steps
    assert gap.min() > 0.1  # the left sole stays left of the right one
    assert int(td["info", "ll_fallback_episode"][0, 0]) <= 10  # of 9,000 TSID solves


@pytest.mark.parametrize("qp", QP_SOLVERS)
@pytest.mark.parametrize("slope_deg", [10.0, -10.0])
def test_alip_planner_walks_digit_on_ten_degree_slopes(slope_deg, qp):
    """The training range's steepest slope (10 deg uphill) and the same downhill at 0.5 m/s: no
    fall, speed along the slope within 0.1 m/s (measured 0.45 up, 0.50 down)."""
    env, td, base, gap = _walk(0.5, 0.0, slope_deg=slope_deg, qp=qp)
    k = int(round(5.0 / env.dt_hl))
    d = base[-1] - base[-1 - k]
    a = np.radians(slope_deg)
    along = (d[0] * np.cos(a) + d[2] * np.sin(a)) / (k * env.dt_hl)
    assert abs(along - 0.5) < 0.1 and gap.min() > 0.1


def test_digit_walks_through_pushes():
    """Pushes in the 3D env (SpatialWorld.set_push at the torso): 0.2 s of 60 N forward, then 40 N
    sideways, at 0.5 m/s under the ALIP planner: no fall, speed recovered."""
    from envs import make_env  # noqa: PLC0415
    from tsl_rl.planners import alip3d_planner_for  # noqa: PLC0415

    env = make_env("digit", num_worlds=1, speed_profile=((0.0, 0.5, 0.0),), slope_range_deg=(0.0, 0.0))
    planner = alip3d_planner_for(env)
    env.set_seed(0)
    td = env.reset()
    w = env.worlds[0]
    for k in range(300):
        if k == 100:
            w.set_push([60.0, 0.0, 0.0], w.d.time, 0.2)
        if k == 200:
            w.set_push([0.0, 40.0, 0.0], w.d.time, 0.2)
        td = env.step(planner(td))["next"]
        assert not td["terminated"].any(), k
    assert abs(float(td["info", "v_avg"][0, 0]) - 0.5) < 0.15


def test_first_stance_right_mirrors_the_left_start_and_random_draws_both():
    """SpatialConfig.first_stance: "right" starts on the right sole, the CoM moving toward it (v_y < 0)
    and the initial action the left sole's position in the mirrored frame (y < 0, inside the
    bounds); the ALIP planner walks 3 s from it. "random" draws both legs over resets, and the
    default "left" keeps the earlier initial action (y sign-flipped, clipped to the bound)."""
    from envs import make_env  # noqa: PLC0415
    from tsl_rl.planners import alip3d_planner_for  # noqa: PLC0415

    left = make_env("digit", num_worlds=1, speed_profile=((0.0, 0.5, 0.0),))
    left.set_seed(0)
    td = left.reset()
    assert int(td["info", "stance"][0, 0]) == 0 and left.worlds[0].d.qvel[1] > 0
    assert left.prev_action[0, 1] == pytest.approx(left.cfg.action_high[1])

    env = make_env("digit", num_worlds=1, speed_profile=((0.0, 0.5, 0.0),), first_stance="right")
    env.set_seed(0)
    td = env.reset()
    w = env.worlds[0]
    assert int(td["info", "stance"][0, 0]) == 1 and w.d.qvel[1] < 0
    swing_y = w.sole_pos(0)[1] - w.com()[1]  # the left sole swings, left of the CoM
    assert swing_y > 0.05 and env.prev_action[0, 1] == pytest.approx(-swing_y, abs=1e-6)
    planner = alip3d_planner_for(env)
    stances = set()
    for _ in range(100):
        td = env.step(planner(td))["next"]
        assert not td["terminated"].any()
        stances.add(int(td["info", "stance"][0, 0]))
    assert stances == {0, 1} and int(td["info", "step_count"][0, 0]) >= 6
    assert abs(float(td["info", "v_avg"][0, 0]) - 0.5) < 0.15

    rnd = make_env("digit", num_worlds=8, first_stance="random")
    rnd.set_seed(0)
    first = rnd.reset()["info", "stance"][:, 0].numpy()
    assert set(first.tolist()) == {0, 1}
    with pytest.raises(ValueError, match="first_stance must be one of"):
        make_env("digit", num_worlds=1, first_stance="both")


def test_the_uphill_limp_follows_the_first_stance_leg():
    """On +10 deg the ALIP + TSID gait at 0.5 m/s is period-2 (results/digit_ppo/README.md): one
    stance ends with the CoM behind the sole, the other well ahead. Which leg takes the short step
    is set by the first stance, so the two starts give mirrored limps."""
    from envs import make_env  # noqa: PLC0415
    from tsl_rl.planners import alip3d_planner_for  # noqa: PLC0415

    ends = {}
    for first in ("left", "right"):
        env = make_env("digit", num_worlds=1, speed_profile=((0.0, 0.5, 0.0),), slope_range_deg=(10.0, 10.0),
                       first_stance=first)
        planner = alip3d_planner_for(env)
        env.set_seed(0)
        td, prev, x = env.reset(), 0 if first == "left" else 1, {0: [], 1: []}
        for t in range(200):
            td = planner(td)
            obs_x = float(td["observation"][0, 0])  # CoM x relative to the stance sole
            td = env.step(td)["next"]
            assert not td["terminated"].any()
            if int(env.stance[0]) != prev:
                if t > 100:
                    x[prev].append(obs_x)
                prev = int(env.stance[0])
        ends[first] = (np.mean(x[0]), np.mean(x[1]))
    (l_left, r_left), (l_right, r_right) = ends["left"], ends["right"]
    assert l_left < 0.0 < 0.2 < r_left  # left-first: the left stance is the short one
    assert r_right < 0.0 < 0.2 < l_right  # right-first: mirrored


@pytest.mark.parametrize("slope_deg", [10.0, -10.0])
def test_upright_start_stands_on_the_slope_as_on_flat_ground(slope_deg):
    """SpatialConfig.upright_start: on a slope the reset pose keeps the torso upright and turns the feet
    flat on the ground, so the CoM sits over the soles as on flat ground (tilt_about's pose, the
    default, leans it H sin(alpha) downhill: 0.2 m behind the soles at +10 deg). The ALIP planner
    walks 3 s at 0.5 m/s from it."""
    from envs import make_env  # noqa: PLC0415
    from envs.world3d import torso_rpy  # noqa: PLC0415
    from tsl_rl.planners import alip3d_planner_for  # noqa: PLC0415

    def reset(slope, upright):
        env = make_env("digit", num_worlds=1, speed_profile=((0.0, 0.5, 0.0),), slope_range_deg=(slope, slope),
                       upright_start=upright)
        env.set_seed(0)
        return env, env.reset()

    flat_x = float(reset(0.0, True)[1]["observation"][0, 0])
    tilted_x = float(reset(slope_deg, False)[1]["observation"][0, 0])
    env, td = reset(slope_deg, True)
    w, a = env.worlds[0], np.radians(slope_deg)
    assert float(td["observation"][0, 0]) == pytest.approx(flat_x, abs=0.02)  # CoM x relative to the stance sole
    assert abs(tilted_x - flat_x) > 0.1
    assert abs(torso_rpy(w.d.qpos[3:7])[1]) < 0.02
    for side in (0, 1):  # each sole touches the ground and lies flat on it as on flat ground
        p = w.sole_pos(side)
        assert p[2] == pytest.approx(np.tan(a) * p[0], abs=1e-6)
        n = w.d.site_xmat[w.sole[side]].reshape(3, 3)[:, 2]
        flat_tilt = 0.025  # rad: the nominal pose's sole pitch on flat ground
        assert np.arctan2(n[0], n[2]) == pytest.approx(flat_tilt - a, abs=0.01)
    planner = alip3d_planner_for(env)
    for _ in range(100):
        td = env.step(planner(td))["next"]
        assert not td["terminated"].any()
    assert int(td["info", "step_count"][0, 0]) >= 6
