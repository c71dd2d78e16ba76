"""One MuJoCo world of a registered 3D robot (Digit; envs.robots.SPATIAL): the model, its pinocchio
twin, a slope, pushes, 1 kHz stepping and the readout the planners and the 3D env use.

Coordinates: world z up; the ground is a plane on a mocap body tilted by the slope alpha about +y
(uphill toward +x), as in the planar worlds (envs/world.py). The TSID works on the pinocchio
twin's state (tsl_rl.control.pin_model: quaternion x y z w, base velocity in the base frame);
`state()` converts MuJoCo's.
"""

import mujoco
import numpy as np

from envs.robots import get_robot, load_model, model_path, spatial_parts
from envs.world import WorldBase
from tsl_rl.control.pin_model import PinTwin


def torso_rpy(quat) -> tuple[float, float, float]:
    """Roll, pitch, yaw [rad] of a w x y z quaternion (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    w, x, y, z = quat
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return float(roll), float(pitch), float(yaw)


def make_twin(robot: str) -> PinTwin:
    """The pinocchio twin of 3D robot `robot`, read from its MJCF file."""
    return PinTwin(model_path(get_robot(robot)))


class SpatialWorld(WorldBase):
    """3D robot `robot` (default Digit) on a slope in one MjData, with its pinocchio twin (the world
    API: envs.world); model and twin default to the robot's own."""

    def __init__(self, robot: str = "digit", model: mujoco.MjModel | None = None, twin: PinTwin | None = None):
        if not isinstance(robot, str):
            raise TypeError(f"SpatialWorld(robot, model=None, twin=None) takes the robot's name first, got "
                            f"{type(robot).__name__}")
        self.parts = spatial_parts(robot)  # raises naming the registered 3D robots
        model = model if model is not None else load_model(robot)[0]
        self.twin = twin if twin is not None else make_twin(robot)
        constants = get_robot(robot)
        self._init_world(model, constants, model.body(constants.torso_body).id)  # the floating torso is the root
        self.sole = tuple(self.m.site(s).id for s in constants.foot_sites)
        for joint in self.parts.foot_pitch_joints:
            if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint) < 0:
                raise ValueError(f"robot {robot!r}: SpatialParts.foot_pitch_joints names {joint!r}, not a joint of "
                                 f"its model")
        q = np.asarray(self.parts.nominal_qpos(model))
        if q.shape != (model.nq,):
            raise ValueError(f"robot {robot!r}: SpatialParts.nominal_qpos gives shape {q.shape}, expected "
                             f"({model.nq},)")

    def stand(self) -> None:
        """Nominal pose on flat ground, soles touching it, at rest."""
        mujoco.mj_resetData(self.m, self.d)
        self.set_slope(self.alpha)
        self.d.qpos[:] = self.parts.nominal_qpos(self.m)
        mujoco.mj_kinematics(self.m, self.d)
        self.d.qpos[2] -= min(self.d.site_xpos[s][2] for s in self.sole)
        mujoco.mj_forward(self.m, self.d)

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """(q, v) in the pinocchio twin's convention."""
        return self.twin.state_from_mujoco(self.d.qpos, self.d.qvel)

    def base_pos(self) -> np.ndarray:
        """Base (torso origin, the IMU) world position [m]."""
        return self.d.qpos[:3].copy()

    def sole_pos(self, side: int) -> np.ndarray:
        """World position of foot `side`'s sole centre [m]."""
        return self.d.site_xpos[self.sole[side]].copy()

    def contact_point(self, leg: int) -> np.ndarray:
        """World position of leg's contact point: its sole centre (a flat foot)."""
        return self.sole_pos(leg)

    def torso_pitch(self) -> float:
        """Torso pitch [rad] (R = Rz(yaw) Ry(pitch) Rx(roll)), positive leaning forward."""
        return torso_rpy(self.d.qpos[3:7])[1]

    def non_foot_contact(self) -> bool:
        """Does a geom other than the feet touch the floor?"""
        for i in range(self.d.ncon):
            c = self.d.contact[i]
            other = c.geom2 if c.geom1 == self.floor_geom else c.geom1 if c.geom2 == self.floor_geom else -1
            if other >= 0 and other not in self.foot_geom:
                return True
        return False

    def step(self, tau: np.ndarray) -> None:
        """One 1 kHz tick: torques, push, mj_step."""
        self._apply_push()
        self.d.ctrl[:] = tau
        mujoco.mj_step(self.m, self.d)
        if self.on_step is not None:
            self.on_step(self.d)
