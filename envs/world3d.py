"""One MuJoCo world of the 3D robot (Digit): the model, its pinocchio twin and TSID, a slope,
pushes, 1 kHz stepping and the readout the planners and the 3D env use.

Coordinates: world z up; the ground is a plane on a mocap body tilted by the slope alpha about +y
(uphill toward +x), as in the planar worlds (envs/world.py). The TSID works on the pinocchio
twin's state (tsl_rl.control.pin_model: quaternion x y z w, base velocity in the base frame);
`state()` converts MuJoCo's.
"""

import mujoco
import numpy as np

from envs.robots.digit import constants as C
from envs.robots.digit_model import XML_PATH, load_digit, nominal_qpos
from envs.world import WorldBase
from tsl_rl.control.pin_model import PinTwin
from tsl_rl.control.tsid import TaskSpaceID, TSIDConfig

SIDE_NAMES = ("l", "r")


def make_tsid(model: mujoco.MjModel, twin: PinTwin, cfg: TSIDConfig, posture_q: np.ndarray) -> TaskSpaceID:
    """Digit's TSID: actuators in ctrl order with their MuJoCo limits, arms held at the posture,
    toe pitch/roll through the toe-motor map, the foot box's sole size."""
    names = [model.joint(model.actuator_trnid[i, 0]).name for i in range(model.nu)]
    toe_pairs = [(names.index(f"toe_pitch_{s}"), names.index(f"toe_roll_{s}")) for s in SIDE_NAMES]
    arms = [f"{j}_{s}" for s in SIDE_NAMES for j in C.ARM_MOTORS]
    half = C.FOOT_BOX["half"]  # box y is the sole's long axis
    return TaskSpaceID(twin, cfg, names, model.actuator_ctrlrange[:, 1].copy(), posture_q,
                       foot_frames=C.ROBOT.foot_sites, base_frame=C.ROBOT.base_site, arm_joints=arms,
                       toe_pairs=toe_pairs, toe_map=C.TOE_MOTOR_MAP, toe_motor_limit=C.TOE_MOTOR_LIMIT,
                       sole_half_size=(half[1], half[0]))


def torso_rpy(quat) -> tuple[float, float, float]:
    """Roll, pitch, yaw [rad] of a w x y z quaternion (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    w, x, y, z = quat
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return float(roll), float(pitch), float(yaw)


class DigitWorld(WorldBase):
    """Digit on a slope in one MjData, with its pinocchio twin (the world API: envs.world)."""

    def __init__(self, model: mujoco.MjModel | None = None, twin: PinTwin | None = None):
        model = model if model is not None else load_digit()
        self.twin = twin if twin is not None else PinTwin(XML_PATH)
        self._init_world(model, C.ROBOT, model.body(C.ROBOT.torso_body).id)  # the floating torso is the root
        self.sole = tuple(self.m.site(s).id for s in C.ROBOT.foot_sites)

    def stand(self) -> None:
        """Nominal pose on flat ground, soles touching it, at rest."""
        mujoco.mj_resetData(self.m, self.d)
        self.set_slope(self.alpha)
        self.d.qpos[:] = nominal_qpos(self.m)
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
