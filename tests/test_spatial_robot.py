"""A 3D robot is its constants, its MJCF, its SpatialParts and one registration: a toy 3D biped
that is not in the repository, added at run time, walks under the ALIP planner and the TSID of
the same 3D core as Digit (envs/spatial_core.py)."""

import dataclasses

import numpy as np
import pytest

TOY3D_JOINTS = ("hip_roll", "hip_yaw", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
TOY3D_TORQUE = {"hip_roll": 150, "hip_yaw": 80, "hip_pitch": 200, "knee": 200, "ankle_pitch": 100, "ankle_roll": 50}
TOY3D_LEG = """
      <body name="hip_roll_{s}" pos="0 {y} 0">
        <joint name="hip_roll_{s}" axis="1 0 0" range="-0.8 0.8"/>
        <inertial pos="0 0 0" mass="1" diaginertia="0.002 0.002 0.002"/>
        <body name="hip_yaw_{s}">
          <joint name="hip_yaw_{s}" axis="0 0 1" range="-0.6 0.6"/>
          <inertial pos="0 0 0" mass="1" diaginertia="0.002 0.002 0.002"/>
          <body name="thigh_{s}">
            <joint name="hip_pitch_{s}" axis="0 1 0" range="-1.6 1.0"/>
            <inertial pos="0 0 -0.08" mass="3" diaginertia="0.02 0.02 0.004"/>
            <geom name="thigh_{s}" type="capsule" fromto="0 0 0 0 0 -0.4" size="0.04"/>
            <body name="shin_{s}" pos="0 0 -0.4">
              <joint name="knee_{s}" axis="0 1 0" range="0.05 2.2"/>
              <inertial pos="0 0 -0.1" mass="1.5" diaginertia="0.015 0.015 0.002"/>
              <geom name="shin_{s}" type="capsule" fromto="0 0 0 0 0 -0.4" size="0.03"/>
              <body name="ankle_{s}" pos="0 0 -0.4">
                <joint name="ankle_pitch_{s}" axis="0 1 0" range="-1.0 1.0"/>
                <inertial pos="0 0 0" mass="0.3" diaginertia="0.0005 0.0005 0.0005"/>
                <body name="foot_{s}">
                  <joint name="ankle_roll_{s}" axis="1 0 0" range="-0.5 0.5"/>
                  <inertial pos="0.02 0 -0.04" mass="0.7" diaginertia="0.001 0.003 0.003"/>
                  <geom name="foot_{s}" type="box" pos="0.02 0 -0.04" size="0.11 0.05 0.02" contype="1"/>
                  <site name="sole_{s}" pos="0.02 0 -0.06" size="0.01"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>"""
# the ground is a plane on a mocap body named "floor" (the worlds tilt it for slopes); only the
# feet touch it; a free-floating torso with the base site at the hips
TOY3D_XML = """<mujoco model="toy3d">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast"/>
  <default>
    <joint armature="0.05" damping="1" limited="true"/>
    <geom contype="0" conaffinity="0" condim="3"/>
  </default>
  <worldbody>
    <body name="ground" mocap="true">
      <geom name="floor" type="plane" size="0 0 0.1" conaffinity="1" priority="100" friction="0.7 0.01 0.005"/>
    </body>
    <body name="torso" pos="0 0 0.85">
      <freejoint name="base"/>
      <inertial pos="0 0 0.2" mass="20" diaginertia="0.5 0.45 0.15"/>
      <geom name="torso" type="box" pos="0 0 0.2" size="0.1 0.14 0.2"/>
      <site name="base" size="0.01"/>""" + "".join(TOY3D_LEG.format(s=s, y=y) for s, y in (("l", 0.1), ("r", -0.1))) \
    + """
    </body>
  </worldbody>
  <actuator>
""" + "".join(f'    <motor name="{j}_{s}" joint="{j}_{s}" ctrlrange="-{TOY3D_TORQUE[j]} {TOY3D_TORQUE[j]}"/>\n'
              for s in "lr" for j in TOY3D_JOINTS) + """  </actuator>
</mujoco>
"""
TOY3D_STAND = {"hip_pitch": -0.4, "knee": 0.8, "ankle_pitch": -0.4}  # both sides: knees forward, soles flat


def toy3d_nominal_qpos(model):
    q = model.qpos0.copy()
    q[:7] = (0.0, 0.0, 0.85, 1.0, 0.0, 0.0, 0.0)
    for s in "lr":
        for joint, angle in TOY3D_STAND.items():
            q[model.jnt_qposadr[model.joint(f"{joint}_{s}").id]] = angle
    return q


def toy3d_tsid(model, twin, cfg, posture_q):
    from tsl_rl.control.tsid import TaskSpaceID  # noqa: PLC0415

    names = [model.joint(model.actuator_trnid[i, 0]).name for i in range(model.nu)]
    return TaskSpaceID(twin, cfg, names, model.actuator_ctrlrange[:, 1].copy(), posture_q,
                       foot_frames=("sole_l", "sole_r"), base_frame="base", sole_half_size=(0.11, 0.05))


@pytest.fixture
def toy3d(tmp_path):
    """A 35 kg 3D biped with 12 motors (hip roll, yaw, pitch, knee, ankle pitch, roll per leg) and
    box feet, added as a new 3D robot is: its MJCF, its SpatialConstants and SpatialParts,
    register_robot and register_spatial_env. Unregistered afterwards."""
    import envs  # noqa: PLC0415
    from envs import robots  # noqa: PLC0415

    (tmp_path / "toy3d.xml").write_text(TOY3D_XML)
    robot = robots.SpatialConstants(
        name="toy3d", model_file=str(tmp_path / "toy3d.xml"), total_mass=35.0, nominal_base_height=0.8,
        physics_dt=0.001, torso_body="torso", base_site="base", foot_bodies=("foot_l", "foot_r"),
        foot_sites=("sole_l", "sole_r"), foot_geoms=("foot_l", "foot_r"), pitch_limit=1.0, min_base_height=0.4,
        speed_range_x=(-0.5, 0.5), speed_range_y=(-0.3, 0.3), step_duration=0.4, swing_clearance=0.06,
        gait_height=0.77, touchdown_min_phase=0.5, action_low=(-0.5, -0.5, -0.2, -0.1),
        action_high=(0.5, 0.05, 0.2, 0.05), min_step_width=0.1, max_slope_deg=15.0)
    parts = robots.SpatialParts(nominal_qpos=toy3d_nominal_qpos, make_tsid=toy3d_tsid,
                                foot_pitch_joints=("ankle_pitch_l", "ankle_pitch_r"))
    robots.register_robot(robot, spatial=parts)
    envs.register_spatial_env("toy3d", "toy3d", envs.RobotTraits(
        lateral=True, hidden=256, low_level="TSID", train_slopes_deg=(0.0, 10.0), reference_gait_speed=0.3,
        physics_dt=0.001, reference_recording={"low_level": "python"}))
    yield "toy3d"
    for table in (envs.REGISTRY, envs.ENV_ROBOT, envs.ROBOT_TRAITS, robots.ROBOTS, robots.BUILDERS, robots.SPATIAL):
        table.pop("toy3d", None)


def _walk(name, vx, vy, low_level, seconds=9.0, worlds=2, **overrides):
    """ALIP planner walk of `worlds` worlds at the constant command (vx, vy) on flat ground;
    returns the env, the last step's TensorDict and the base positions (T, worlds, 3)."""
    import envs  # noqa: PLC0415
    from tsl_rl.planners import alip3d_planner_for  # noqa: PLC0415

    env = envs.make_env(name, num_worlds=worlds, low_level=low_level, speed_range=(vx, vx), speed_range_y=(vy, vy),
                        speed_resample_prob=0.0, slope_range_deg=(0.0, 0.0), **overrides)
    planner = alip3d_planner_for(env)
    env.set_seed(0)
    td, base = env.reset(), []
    for _ in range(int(round(seconds / env.dt_hl))):
        td = env.step(planner(td))["next"]
        assert not td["terminated"].any()
        base.append(td["info", "base_pos"].numpy().astype(float))
    return env, td, np.array(base)


@pytest.mark.parametrize("vx,vy", [(0.3, 0.0), (0.0, 0.2)])
def test_a_new_3d_robot_walks_under_the_alip_planner_and_the_compiled_tsid(toy3d, vx, vy):
    """The toy biped, registered at run time, walks 9 s (2 worlds) at 0.3 m/s forward and at
    0.2 m/s sideways without a fall, within 0.05 m/s of the command over the last 5 s (measured
    0.296 / 0.190 m/s), in about 0.4 s steps. Its config's defaults are its constants'.
    Measured beyond the test (seed 0, one world): -0.3 m/s walks (0.287); at 0.5 m/s it stays up
    but its speed swings between 0.32 and 0.55 m/s; at 0.8 m/s it falls after 2.5 s: after each
    touchdown the Python TSID's stance normal force peaks at 1.5 mg (519 N), lifting the base up to
    6 cm above its height reference, then drops to its 5 N minimum (planner, gait and TSID weights
    are Digit's)."""
    env, td, base = _walk(toy3d, vx, vy, "compiled")
    assert env.cfg.robot == "toy3d" and env.cfg.action_high == (0.5, 0.05, 0.2, 0.05)
    assert env.cfg.gait.nominal_height == 0.77 and env.cfg.episode.min_base_height == 0.4
    assert abs(env.worlds[0].mass - 35.0) < 1e-9 and env.model.nu == 12
    k = int(round(5.0 / env.dt_hl))
    v = (base[-1, :, :2] - base[-1 - k, :, :2]) / (k * env.dt_hl)
    assert np.all(np.linalg.norm(v - np.array([vx, vy]), axis=1) < 0.05), v
    assert int(td["info", "step_count"].min()) >= 18
    assert int(td["info", "ll_fallback_episode"].max()) == 0


def test_a_new_3d_robot_steps_alike_under_the_python_and_the_compiled_tsid(toy3d):
    """The Python TSID (pinocchio + piqp) and the compiled one (C++) walk the toy the same way:
    base positions within 2 mm after 2 s (the QP solvers differ at their tolerances)."""
    _, _, python = _walk(toy3d, 0.3, 0.0, "python", seconds=2.0, worlds=1)
    _, _, compiled = _walk(toy3d, 0.3, 0.0, "compiled", seconds=2.0, worlds=1)
    assert np.abs(python - compiled).max() < 2e-3, np.abs(python - compiled).max()


def test_a_new_3d_robot_stands_flat_on_a_slope_through_its_foot_pitch_joints(toy3d):
    """upright_start on a 10 deg slope turns the toy's soles flat on the ground (its
    SpatialParts.foot_pitch_joints, the ankle pitch) and keeps the torso upright."""
    import envs  # noqa: PLC0415
    from envs.world3d import torso_rpy  # noqa: PLC0415

    core = envs.make_core(toy3d, num_worlds=1, slope_range_deg=(10.0, 10.0), upright_start=True)
    core.seed_np(0)
    core.reset_np()
    w, a = core.worlds[0], np.radians(10.0)
    normal = np.array([-np.sin(a), 0.0, np.cos(a)])  # the ground's, uphill toward +x
    for side in (0, 1):
        assert np.dot(w.d.site_xmat[w.sole[side]].reshape(3, 3)[:, 2], normal) > np.cos(np.radians(0.5))
        assert abs(w.sole_pos(side)[2] - np.tan(a) * w.sole_pos(side)[0]) < 2e-3  # on the ground
    assert abs(torso_rpy(w.d.qpos[3:7])[1]) < 0.05


def test_a_3d_registration_is_checked_by_name(toy3d):
    """register_robot takes SpatialParts with a SpatialConstants only, and needs them for one; the
    3D env and config refuse a planar robot; a config takes its robot-given fields from the
    robot's constants only."""
    import envs  # noqa: PLC0415
    from envs import robots  # noqa: PLC0415
    from envs.spatial_core import SpatialConfig, robot_defaults  # noqa: PLC0415

    toy = robots.get_robot(toy3d)
    with pytest.raises(ValueError, match="needs its SpatialParts"):
        robots.register_robot(dataclasses.replace(toy, name="bad3d"))
    with pytest.raises(ValueError, match="needs its SpatialParts"):
        robots.register_robot(dataclasses.replace(robots.get_robot("rabbit"), name="bad3d"),
                              spatial=robots.SPATIAL[toy3d])
    with pytest.raises(ValueError, match="does not exist"):
        robots.register_robot(dataclasses.replace(toy, name="bad3d", model_file="/nonexistent/toy.xml"),
                              spatial=robots.SPATIAL[toy3d])
    with pytest.raises(ValueError, match="make_tsid must be a callable"):
        dataclasses.replace(robots.SPATIAL[toy3d], make_tsid=None)
    with pytest.raises(ValueError, match="foot_pitch_joints"):
        dataclasses.replace(robots.SPATIAL[toy3d], foot_pitch_joints="ab")
    with pytest.raises(ValueError, match="action_low needs 4 entries"):
        dataclasses.replace(toy, action_low=(-0.5, -0.5, -0.2))
    with pytest.raises(ValueError, match="one geometry"):
        dataclasses.replace(toy, variants={"thick": {"foot_l": 0.05}})
    assert "bad3d" not in robots.ROBOTS
    from envs.world3d import SpatialWorld  # noqa: PLC0415

    with pytest.raises(TypeError, match="robot's name first"):
        SpatialWorld(robots.load_model(toy3d)[0])
    with pytest.raises(ValueError, match="not a joint of its model"):
        robots.register_robot(dataclasses.replace(toy, name="bad3d"), spatial=dataclasses.replace(
            robots.SPATIAL[toy3d], foot_pitch_joints=("ankle_l", "ankle_pitch_r")))
        SpatialWorld("bad3d")
    robots.ROBOTS.pop("bad3d", None), robots.BUILDERS.pop("bad3d", None), robots.SPATIAL.pop("bad3d", None)
    # the HL period from the robot's constants when its traits leave physics_dt at 0
    envs.register_spatial_env("toy3d_dt", toy3d, dataclasses.replace(envs.robot_traits(toy3d), physics_dt=0.0),
                              replace=True)
    try:
        assert envs.hl_period("toy3d_dt") == pytest.approx(0.03)
    finally:
        envs.REGISTRY.pop("toy3d_dt"), envs.ENV_ROBOT.pop("toy3d_dt")
        envs.ROBOT_TRAITS[toy3d] = dataclasses.replace(envs.robot_traits(toy3d), physics_dt=0.001)
    with pytest.raises(ValueError, match="not a registered 3D robot"):
        envs.register_spatial_env("bad3d", "rabbit")
    with pytest.raises(ValueError, match="not a registered 3D robot"):
        SpatialConfig.for_robot("walker2d")
    with pytest.raises(ValueError, match="outside"):
        envs.make_config(toy3d, slope_range_deg=(0.0, 20.0))  # beyond the toy's 15 deg
    with pytest.raises(TypeError, match="missing"):  # no robot's defaults without the robot's constants
        SpatialConfig(robot="toy3d")
    assert SpatialConfig(**robot_defaults(robots.get_robot("digit"))) == envs.make_config("digit")


def test_a_new_3d_robot_gets_its_end_to_end_baseline_from_a_recorded_reference(toy3d, tmp_path):
    """The joint-PD baseline of the same 3D core takes the toy as it is: its reference cycle
    recorded by recipes/make_reference_gait.py (ALIP planner + Python TSID at 0.3 m/s: two steps,
    left touchdown to left touchdown), then register_end_to_end_env gives SpatialEndToEndEnv with
    its 12 motors (39-d observation, gains from the torque limits). Replaying the reference's motor
    angles as PD targets from the reference start keeps it up for 1 s with the joint reward near 1."""
    import make_reference_gait  # noqa: PLC0415  (pytest's pythonpath holds recipes/)

    import envs  # noqa: PLC0415
    from envs.reference_gait import load_reference  # noqa: PLC0415
    from envs.spatial_end_to_end_core import default_gains, obs_dim  # noqa: PLC0415

    path = tmp_path / "toy3d_reference.csv"
    path.write_text(make_reference_gait.record(toy3d, 0.3, 4.0, 50))
    ref = load_reference(toy3d, path)
    assert 2 * 0.8 * 0.4 <= ref.cycle_duration <= 2 * 1.05 * 0.4 and abs(ref.speed - 0.3) < 0.1, ref
    envs.register_end_to_end_env("toy3d_e2e", toy3d, reference_file=str(path))
    try:
        core = envs.make_core("toy3d_e2e", num_worlds=2, speed_range=(0.3, 0.3), speed_range_y=(0.0, 0.0),
                              speed_resample_prob=0.0, slope_range_deg=(0.0, 0.0))
        assert type(core).__name__ == "SpatialEndToEndCore" and core.obs.shape == (2, obs_dim(12)) == (2, 39)
        assert core.cfg.episode.min_base_height == 0.4 and core.cfg.speed_range_y == (0.0, 0.0)
        assert core.cfg.joint_pd.kp == () and default_gains(envs.robots.load_model(toy3d)[0])[0][3] == 200 / 0.25
        core.seed_np(0)
        core.reset_np()
        for _ in range(33):  # 1 s
            v = core.v_des[:, 0]
            phase = (core.phase + core.dt_hl / core.reference.cycle_duration(v)) % 1.0  # the step's end phase
            q_ref = core.reference.at(phase, v)[0][:, core.joint_qpos]
            _, _, terminated, _, _ = core.step_np(np.clip(q_ref, core.low, core.high))
            assert not terminated.any()
        assert np.all(core.terms[:, 1] > 0.8), core.terms  # r_joint: the motors follow the reference
    finally:
        for table in (envs.REGISTRY, envs.ENV_ROBOT):
            table.pop("toy3d_e2e", None)
