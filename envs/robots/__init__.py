"""Robot models: compile a robot's MJCF (with its geometry variant) into an MjModel.

A planar robot is its RobotConstants (envs/robots/<name>/constants.py) plus a model builder,
(constants, variant) -> MjSpec; `register_robot` adds one (the built-in robots are registered
below), and `envs.register_task_space_env` gives it a task-space env."""

from collections.abc import Callable
from pathlib import Path

import mujoco

from envs.robots.rabbit.constants import ROBOT as RABBIT
from envs.robots.spec import RobotConstants
from envs.robots.walker2d.constants import ROBOT as WALKER2D

ROBOTS: dict[str, RobotConstants] = {"rabbit": RABBIT, "walker2d": WALKER2D}
_HERE = Path(__file__).parent


def get_robot(name: str) -> RobotConstants:
    """Constants of robot `name`; raises ValueError listing the known robots."""
    if name not in ROBOTS:
        raise ValueError(f"unknown robot {name!r}; expected one of {sorted(ROBOTS)}")
    return ROBOTS[name]


def _rabbit_spec(robot: RobotConstants, variant: str) -> mujoco.MjSpec:
    spec = mujoco.MjSpec.from_file(str(_HERE / "rabbit" / robot.model_file))
    for geom_name, radius in robot.variants[variant].items():
        geom = spec.geom(geom_name)
        geom.size[0] = radius
        if geom.type == mujoco.mjtGeom.mjGEOM_SPHERE:  # keep the contact 0.40 m below the knee
            geom.pos = [0.0, 0.0, -(robot.shank_length - radius)]
            spec.site(geom_name).pos = [0.0, 0.0, -(robot.shank_length - radius)]
        elif geom_name.startswith("shin"):
            geom.fromto = [0.0, 0.0, 0.0, 0.0, 0.0, -(robot.shank_length - 2 * radius)]
    return spec


def mjcf_spec(robot: RobotConstants, variant: str) -> mujoco.MjSpec:
    """The generic builder: robot.model_file as an MJCF path (absolute, or relative to
    envs/robots/<name>/), each variant's geoms resized to their radius."""
    path = Path(robot.model_file)
    spec = mujoco.MjSpec.from_file(str(path if path.is_absolute() else _HERE / robot.name / path))
    for geom_name, radius in robot.variants.get(variant, {}).items():
        spec.geom(geom_name).size[0] = radius
    return spec


def _walker2d_spec(robot: RobotConstants) -> mujoco.MjSpec:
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


def load_model(name: str, variant: str | None = None) -> tuple[mujoco.MjModel, RobotConstants]:
    """Compile robot `name` in geometry `variant` (default: its first variant)."""
    robot = get_robot(name)
    variant = variant or next(iter(robot.variants))
    if variant not in robot.variants:
        raise ValueError(f"unknown variant {variant!r} for {name}; expected one of {sorted(robot.variants)}")
    if name not in BUILDERS:
        raise ValueError(f"no model builder for planar robot {name!r}; expected one of {sorted(BUILDERS)}")
    return BUILDERS[name](robot, variant).compile(), robot


# robot name -> (constants, variant) -> MjSpec
BUILDERS: dict[str, Callable[[RobotConstants, str], mujoco.MjSpec]] = {
    "rabbit": _rabbit_spec, "walker2d": lambda robot, variant: _walker2d_spec(robot)}


def register_robot(robot: RobotConstants, build_spec: Callable[[RobotConstants, str], mujoco.MjSpec] = mjcf_spec,
                   replace: bool = False) -> None:
    """Add planar robot `robot` (its constants) with its model builder (default: mjcf_spec of
    robot.model_file). A name already taken is refused unless replace. A registration lives in
    this process: worker processes see robots registered at import time (in this module)."""
    if robot.name in ROBOTS and not replace:
        raise ValueError(f"robot {robot.name!r} is already registered; pass replace=True to redefine it")
    if not robot.variants:
        raise ValueError(f"robot {robot.name!r} needs at least one geometry variant (e.g. variants={{'ideal': {{}}}})")
    ROBOTS[robot.name] = robot
    BUILDERS[robot.name] = build_spec
