import mujoco
import numpy as np
import pytest

from envs import make_env
from envs.robots import ROBOTS, load_model


@pytest.mark.parametrize("name", list(ROBOTS))
def test_model_mass_and_step(name):
    m, robot = load_model(name)
    tol = 0.01 if name == "digit" else 1e-3  # Digit: the DG1 masses' sum, rounded to 10 g (47.925 kg compiled)
    assert abs(m.body_subtreemass[m.body(robot.torso_body).id] - robot.total_mass) < tol
    assert m.opt.timestep == 0.001 and m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST


@pytest.mark.parametrize("name", list(ROBOTS))
def test_every_robot_is_one_description_of_its_compiled_model(name):
    """Planar or 3D, each registered robot's constants are a RobotDescription whose names exist in
    the model load_model compiles, with its action bounds ordered."""
    from envs.robots.spec import RobotDescription  # noqa: PLC0415

    m, robot = load_model(name)
    assert isinstance(robot, RobotDescription) and robot.name == name
    for body in (robot.torso_body, *robot.foot_bodies):
        m.body(body)  # KeyError if absent
    for site in (robot.base_site, *robot.foot_sites):
        m.site(site)
    for geom in robot.foot_geoms:
        m.geom(geom)
    assert all(lo <= hi for lo, hi in zip(robot.action_low, robot.action_high, strict=True))  # planar: p_sw_y = 0
    assert robot.step_duration > 0 and robot.min_base_height < robot.nominal_base_height


def test_rabbit_variants_keep_inertia():
    mi, _ = load_model("rabbit", "ideal")
    mr, _ = load_model("rabbit", "real")
    assert np.allclose(mi.body_mass, mr.body_mass) and np.allclose(mi.body_inertia, mr.body_inertia)
    assert mr.geom_size[mr.geom("foot_l").id][0] == 0.02


WORLD_API = ("set_slope", "ground_height", "set_push", "step", "forward", "foot_in_contact", "foot_force",
             "non_foot_contact", "contact_point", "base_pos", "com", "torso_pitch", "point_velocity",
             "angular_momentum", "angular_momentum_bodies")


@pytest.mark.parametrize("name", ["rabbit", "walker2d", "digit"])
def test_one_world_api_planar_and_3d(name):
    """The planar World and the 3D SpatialWorld answer the same readout calls, with the same meaning:
    after a reset the robot stands upright on its feet (loaded once stepped, nothing else touching), its base
    above the CoM's ground point, the momentum about any point is the subtree sum's (an
    independent per-body sum) for any velocity, and a point's velocity is the Jacobian's."""
    env = make_env(name, num_worlds=1)
    env.set_seed(0)
    env.reset()
    w = env.worlds[0]
    for attr in WORLD_API:
        assert callable(getattr(w, attr)), attr
    w.forward()
    assert abs(w.torso_pitch()) < 0.3 and not w.non_foot_contact()
    for _ in range(5):  # 5 ms unactuated: the feet, placed at zero penetration, are loaded
        w.step(np.zeros(w.m.nu))
    assert w.foot_force(0) + w.foot_force(1) > 0.1 * w.mass * 9.81
    stance = [leg for leg in (0, 1) if w.foot_in_contact(leg)]
    assert stance and all(w.contact_point(leg)[2] < w.com()[2] - 0.3 for leg in stance)
    assert w.base_pos()[2] > w.contact_point(stance[0])[2] + 0.3
    w.d.qvel[:] = np.random.default_rng(1).normal(size=w.m.nv)
    w.forward()
    p = w.contact_point(stance[0])
    L, L_com = w.angular_momentum(p)
    assert np.allclose(L, w.angular_momentum_bodies(p), atol=1e-6)
    assert np.allclose(L_com, w.angular_momentum_bodies(w.com()), atol=1e-6)
    jacp = np.zeros((3, w.m.nv))
    mujoco.mj_jac(w.m, w.d, jacp, None, w.com(), w.base_body)
    assert np.allclose(w.point_velocity(w.com(), w.base_body), jacp @ w.d.qvel)


@pytest.mark.parametrize("name", ["rabbit", "walker2d"])
def test_angular_momentum_subtree_matches_body_sum(name):
    env = make_env(name, num_worlds=1, init_qvel_std=0.5)
    env.set_seed(3)
    env.reset()
    w = env.worlds[0]
    w.d.qvel[:] = np.random.default_rng(0).normal(size=w.m.nv)
    mujoco.mj_forward(w.m, w.d)
    p = w.contact_point(0)
    L, _ = w.angular_momentum(p)
    assert np.allclose(L, w.angular_momentum_bodies(p), atol=1e-6)


def test_slope_tilts_ground_and_pose_stands_on_it():
    env = make_env("walker2d", num_worlds=1, slope_range_deg=(10.0, 10.0))
    env.reset()
    w = env.worlds[0]
    a = np.deg2rad(10.0)
    assert np.allclose(w.normal, [-np.sin(a), 0, np.cos(a)])
    for leg in (0, 1):
        pc = w.contact_point(leg)
        assert abs(pc[2] - np.tan(a) * pc[0]) < 1e-6


def test_push_applies_force_in_window():
    env = make_env("rabbit", num_worlds=1)
    env.reset()
    w = env.worlds[0]
    w.set_push([50.0, 0, 0], start=0.0, duration=0.005)
    w.step(np.zeros(w.m.nu))
    assert w.d.xfrc_applied[w.base_body, 0] == 50.0
    for _ in range(10):
        w.step(np.zeros(w.m.nu))
    assert w.d.xfrc_applied[w.base_body, 0] == 0.0


def test_one_world_api_for_the_planar_and_the_3d_robot():
    """World (planar) and SpatialWorld (3D) share WorldBase's API (envs/world.py): base body and
    mass, feet and floor geoms, the tilted ground, pushes applied tick by tick on the base body,
    step(ctrl), foot contacts."""
    from envs.world import WorldBase  # noqa: PLC0415

    for name in ("rabbit", "digit"):
        w = make_env(name, num_worlds=1).worlds[0]
        assert isinstance(w, WorldBase)
        assert w.mass == pytest.approx(float(w.m.body_subtreemass[w.root_body])) and w.mass > 10
        assert len(w.foot_geom) == 2 and w.floor_geom >= 0
        w.set_slope(np.deg2rad(5.0))
        assert w.ground_height(1.0) == pytest.approx(np.tan(np.deg2rad(5.0)))
        w.set_push([30.0, 0.0, 0.0], start=float(w.d.time), duration=0.002)
        w.step(np.zeros(w.m.nu))
        assert w.d.xfrc_applied[w.base_body, 0] == 30.0, name  # during the window
        w.step(np.zeros(w.m.nu))
        w.step(np.zeros(w.m.nu))
        assert w.d.xfrc_applied[w.base_body, 0] == 0.0, name  # after it
        assert isinstance(w.foot_in_contact(0), bool) and w.non_foot_contact() in (0, 1, False, True)
        assert w.base_pos().shape == (3,) and w.com().shape == (3,)
