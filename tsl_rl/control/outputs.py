"""Task-space outputs of a planar biped measured on MuJoCo data (shared by every LL controller).

The data must be in the state after `mj_step1` (kinematics, M, bias forces and velocities of the
current state computed). Planar robots move in the world x-z plane; rows 0 and 2 of a point
Jacobian are x and z, row 1 of a rotational Jacobian is the pitch rate about +y.
"""

from dataclasses import dataclass

import mujoco
import numpy as np


@dataclass(frozen=True)
class PlanarTaskModel:
    """Model indices the controllers need (filled by the env from the robot's constants)."""

    base_site: int
    torso_body: int
    foot_body: tuple[int, int]  # (left, right)
    foot_site: tuple[int, int]
    foot_radius: tuple[float, float]  # m; contact point = site - radius * ground normal
    flat_feet: bool  # adds swing and stance foot pitch outputs
    act_dof: tuple[int, ...]  # dof driven by each actuator, in model (d.ctrl) order, gear 1
    torque_limit: tuple[float, ...]  # N m per actuator

    @property
    def n_outputs(self) -> int:
        """4 for point feet, 6 for flat feet."""
        return 6 if self.flat_feet else 4


def body_pitch(xmat) -> float:
    """Pitch about +y of a body frame (rotation matrix as 9 row-major floats) [rad]."""
    return float(np.arctan2(xmat[2], xmat[8]))


class PlanarOutputs:
    """Measures y, y_dot, J_y, J_y_dot q_dot and the stance contact Jacobian of a planar robot."""

    def __init__(self, model: mujoco.MjModel, task: PlanarTaskModel):
        self.m, self.task = model, task
        nv = model.nv
        self.n_y = task.n_outputs
        self.jp = np.zeros((3, 3, nv))  # point Jacobians: base, stance contact, swing point
        self.jr = np.zeros((3, 3, nv))  # rotational: torso, stance foot, swing foot
        self.jpd = np.zeros((3, 3, nv))
        self.jrd = np.zeros((3, 3, nv))
        self.J = np.zeros((self.n_y, nv))
        self.Jd = np.zeros((self.n_y, nv))
        self.Jc = np.zeros((2, nv))
        self.Jcd = np.zeros((2, nv))

    def contact_point(self, d: mujoco.MjData, leg: int, normal: np.ndarray) -> np.ndarray:
        """World position of leg's contact point: site minus foot radius along the normal."""
        return d.site_xpos[self.task.foot_site[leg]] - self.task.foot_radius[leg] * normal

    def measure(self, d: mujoco.MjData, stance: int, normal: np.ndarray):
        """Fill Jacobians; return (y, y_dot, J_y, Jdot_y qdot, J_c, Jdot_c qdot), rows in the
        order (pitch, height, swing x, swing z[, swing foot pitch, stance foot pitch])."""
        m, t = self.m, self.task
        swing = 1 - stance
        p_base = d.site_xpos[t.base_site]
        p_st = self.contact_point(d, stance, normal)
        p_sw = self.contact_point(d, swing, normal)
        pts = (p_base, p_st, p_sw)
        bodies = (t.torso_body, t.foot_body[stance], t.foot_body[swing])
        for k in range(3):
            mujoco.mj_jac(m, d, self.jp[k], self.jr[k], pts[k], bodies[k])
            mujoco.mj_jacDot(m, d, self.jpd[k], self.jrd[k], pts[k], bodies[k])
        jp, jr, jpd, jrd, J, Jd = self.jp, self.jr, self.jpd, self.jrd, self.J, self.Jd
        J[0] = jr[0, 1]
        Jd[0] = jrd[0, 1]
        J[1] = jp[0, 2] - jp[1, 2]
        Jd[1] = jpd[0, 2] - jpd[1, 2]
        J[2] = jp[2, 0] - jp[0, 0]
        Jd[2] = jpd[2, 0] - jpd[0, 0]
        J[3] = jp[2, 2] - jp[0, 2]
        Jd[3] = jpd[2, 2] - jpd[0, 2]
        y = [body_pitch(d.xmat[t.torso_body]), p_base[2] - p_st[2], p_sw[0] - p_base[0], p_sw[2] - p_base[2]]
        if t.flat_feet:
            J[4], Jd[4] = jr[2, 1], jrd[2, 1]
            J[5], Jd[5] = jr[1, 1], jrd[1, 1]
            y += [body_pitch(d.xmat[t.foot_body[swing]]), body_pitch(d.xmat[t.foot_body[stance]])]
        self.Jc[0], self.Jc[1] = jp[1, 0], jp[1, 2]
        self.Jcd[0], self.Jcd[1] = jpd[1, 0], jpd[1, 2]
        qvel = d.qvel
        return np.array(y), J @ qvel, J, Jd @ qvel, self.Jc, self.Jcd @ qvel
