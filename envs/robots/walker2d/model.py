"""Walker2D's model builder: gymnasium's walker2d_v5.xml modified with mujoco.MjSpec as
constants.py lists (1 ms implicitfast, torque motors in N m, the thigh range, stiffer foot
contacts, a per-world floor on a mocap body, base and sole sites)."""

from pathlib import Path

import mujoco

from envs.robots.spec import RobotConstants


def build_spec(robot: RobotConstants, variant: str = "") -> mujoco.MjSpec:
    import gymnasium  # noqa: PLC0415  (only needed for this model)

    path = Path(gymnasium.__file__).parent / "envs" / "mujoco" / "assets" / "walker2d_v5.xml"
    spec = mujoco.MjSpec.from_file(str(path))
    spec.option.timestep = 0.001
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    for act in spec.actuators:  # direct torque motors in N m, named after their joints
        act.name = act.target
        act.gear[0] = 1.0
        act.ctrlrange = [-robot.torque_limit, robot.torque_limit]
    for name in ("thigh_joint", "thigh_left_joint"):  # let the thigh swing forward too
        spec.joint(name).range = [-150.0, 90.0]  # degrees: the file sets compiler angle="degree"
    # floor -> plane on a mocap body so each MjData carries its own slope
    floor = spec.geom("floor")
    floor.delete() if hasattr(floor, "delete") else spec.delete(floor)
    ground = spec.worldbody.add_body(name="ground", mocap=True)
    ground.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.1],
                    contype=0, conaffinity=1, rgba=[0.8, 0.9, 0.8, 1])
    # 2 ms foot-contact time constant (default 20 ms; MuJoCo's floor is 2 x timestep): the
    # stance foot's soft-contact creep fell from 13-15 mm to < 10 mm per step
    for geom in robot.foot_geoms:
        spec.geom(geom).solref = [0.002, 1.0]
    spec.body("torso").add_site(name="base", pos=[0, 0, -0.2], size=[0.01, 0, 0])
    # sole midpoints in the foot frames (foot capsule axis at z = 0.1, radius 0.06)
    for body, site in zip(robot.foot_bodies, robot.foot_sites, strict=True):
        spec.body(body).add_site(name=site, pos=[-0.1, 0, 0.04], size=[0.01, 0, 0])
    return spec
