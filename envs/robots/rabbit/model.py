"""RABBIT's model builder: rabbit.xml with the geometry variant's link and foot radii (the foot
spheres moved so that the contact stays shank_length below the knee)."""

from pathlib import Path

import mujoco

from envs.robots.spec import RobotConstants

_HERE = Path(__file__).parent


def build_spec(robot: RobotConstants, variant: str) -> mujoco.MjSpec:
    spec = mujoco.MjSpec.from_file(str(_HERE / robot.model_file))
    for geom_name, radius in robot.variants[variant].items():
        geom = spec.geom(geom_name)
        geom.size[0] = radius
        if geom.type == mujoco.mjtGeom.mjGEOM_SPHERE:  # keep the contact 0.40 m below the knee
            geom.pos = [0.0, 0.0, -(robot.shank_length - radius)]
            spec.site(geom_name).pos = [0.0, 0.0, -(robot.shank_length - radius)]
        elif geom_name.startswith("shin"):
            geom.fromto = [0.0, 0.0, 0.0, 0.0, 0.0, -(robot.shank_length - 2 * radius)]
    return spec
