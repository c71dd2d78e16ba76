"""One MuJoCo world: a robot on a slope, 1 kHz stepping, contacts, pushes, state readout.

`WorldBase` is what every world has, planar (`World`, here) and 3D (`envs.world3d.SpatialWorld`):
the model and its MjData (`m`, `d`, `dt`), the robot's constants, its base body (`base_body`:
the torso, where pushes act) and mass, the foot and floor geoms, the tilted ground (`set_slope`,
`alpha`, `normal`, `ground_height`), pushes (`set_push`, applied tick by tick), `step(ctrl)` (one
physics tick with actuator commands, then `on_step(d)` if set), `forward()`, and one readout:
`foot_in_contact(leg)`, `foot_force(leg)`, `non_foot_contact()`, `contact_point(leg)`,
`base_pos()`, `com()`, `torso_pitch()`, `point_velocity(point, body)` and
`angular_momentum(point)`. The planar World adds the planar task model, its packed readout and
the stand-pose IK; SpatialWorld adds the pinocchio twin (`state()`) and the sole sites.

Planar stepping
keeps the invariant "mj_step1 has run for the current state": kinematics, M, bias
forces, contacts and velocities always describe the state that is read or controlled. A tick is
`ctrl -> mj_step2 -> mj_step1` (the same as mj_step, but the readout is never stale).

The ground is a plane on a mocap body tilted by the slope alpha about +y (uphill toward +x):
its height is z = x tan(alpha) and its normal n = (-sin alpha, 0, cos alpha); gravity stays
along -z, so contact normals tilt with the ground.

Contact point of a foot: the foot site minus the foot radius along n (the lowest point of a
point-foot sphere; the sole midpoint of a flat foot, whose radius is 0).
"""

import mujoco
import numpy as np

from envs.robots.spec import RobotConstants
from tsl_rl.control.outputs import PlanarTaskModel, body_pitch


def task_model(model: mujoco.MjModel, robot: RobotConstants) -> PlanarTaskModel:
    """Controller indices of `robot` in the compiled `model`."""

    def _id(kind, name):
        i = mujoco.mj_name2id(model, kind, name)
        if i < 0:
            raise ValueError(f"{robot.name}: no {kind.name} named {name!r} in the model")
        return i

    obj = mujoco.mjtObj
    S, B, G, A = obj.mjOBJ_SITE, obj.mjOBJ_BODY, obj.mjOBJ_GEOM, obj.mjOBJ_ACTUATOR
    feet_geoms = [_id(G, g) for g in robot.foot_geoms]
    radius = tuple(0.0 if robot.flat_feet else float(model.geom_size[g][0]) for g in feet_geoms)
    if sorted(_id(A, a) for a in robot.actuators) != list(range(model.nu)):
        raise ValueError(f"{robot.name}: actuators {robot.actuators} do not cover the model's {model.nu}")
    act = range(model.nu)  # model order: u[i] is d.ctrl[i]
    return PlanarTaskModel(
        base_site=_id(S, robot.base_site),
        torso_body=_id(B, robot.torso_body),
        foot_body=tuple(_id(B, b) for b in robot.foot_bodies),
        foot_site=tuple(_id(S, s) for s in robot.foot_sites),
        foot_radius=radius,
        flat_feet=robot.flat_feet,
        act_dof=tuple(int(model.jnt_dofadr[model.actuator_trnid[a, 0]]) for a in act),
        torque_limit=tuple(float(model.actuator_ctrlrange[a, 1]) for a in act),
    )


class WorldBase:
    """What every world has (module docstring); subclasses call `_init_world` and define `step`,
    `non_foot_contact`, `contact_point`, `base_pos` and `torso_pitch`."""

    def _init_world(self, model: mujoco.MjModel, robot, base_body: int) -> None:
        self.m, self.robot = model, robot
        self.d = mujoco.MjData(model)
        self.dt = float(model.opt.timestep)
        self.base_body = int(base_body)  # the torso: pushes act on it
        self.root_body = int(model.body_rootid[self.base_body])
        self.mass = float(model.body_subtreemass[self.root_body])  # the whole robot [kg]
        self.foot_geom = tuple(int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n)) for n in robot.foot_geoms)
        self.floor_geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
        self.push_force = np.zeros(3)
        self.push_window = (0.0, 0.0)  # [start, end) in s of world time
        self.on_step = None  # optional callable(MjData) after every tick of step() (recorders)
        self.index = 0  # this world's index among its core's worlds (per-world low-level state)
        self.set_slope(0.0)

    # ------------------------------------------------------------------ ground and pushes
    def set_slope(self, alpha: float) -> None:
        """Tilt the ground by alpha [rad] about +y (uphill toward +x)."""
        self.alpha = float(alpha)
        q = np.zeros(4)
        mujoco.mju_axisAngle2Quat(q, np.array([0.0, 1.0, 0.0]), -self.alpha)
        self.d.mocap_quat[0] = q
        self.d.mocap_pos[0] = 0.0
        self.normal = np.array([-np.sin(self.alpha), 0.0, np.cos(self.alpha)])

    def ground_height(self, x):
        """Ground z [m] at horizontal position x [m]."""
        return np.tan(self.alpha) * x

    def set_push(self, force, start: float, duration: float) -> None:
        """Apply `force` (3,) [N] at the base body from world time start [s] for duration [s]."""
        self.push_force = np.asarray(force, dtype=float).reshape(3)
        self.push_window = (float(start), float(start) + float(duration))

    def _apply_push(self) -> None:
        """The push force on the base body if world time is in its window, else none."""
        t0, t1 = self.push_window
        self.d.xfrc_applied[self.base_body, :3] = self.push_force if t0 <= self.d.time < t1 else 0.0

    def forward(self) -> None:
        """Recompute everything for the current qpos/qvel (mj_forward)."""
        mujoco.mj_forward(self.m, self.d)

    # ------------------------------------------------------------------ contacts
    def foot_in_contact(self, leg: int) -> bool:
        """Does leg's foot geom touch the ground?"""
        ncon = self.d.ncon
        if ncon == 0:
            return False
        geoms = self.d.contact.geom[:ncon]
        return bool(np.any(geoms == self.foot_geom[leg]))

    def foot_force(self, leg: int) -> float:
        """Normal force [N] of the floor on leg's foot (sum over its contacts)."""
        total, f6 = 0.0, np.zeros(6)
        for i in range(self.d.ncon):
            c = self.d.contact[i]
            if self.foot_geom[leg] in (c.geom1, c.geom2) and self.floor_geom in (c.geom1, c.geom2):
                mujoco.mj_contactForce(self.m, self.d, i, f6)
                total += f6[0]
        return total

    # ------------------------------------------------------------------ readout
    def com(self) -> np.ndarray:
        """Whole-robot CoM [m]."""
        return self.d.subtree_com[self.root_body].copy()

    def point_velocity(self, point, body: int) -> np.ndarray:
        """World velocity [m/s] of a world point attached to body."""
        jacp = np.zeros((3, self.m.nv))
        mujoco.mj_jac(self.m, self.d, jacp, None, np.asarray(point, dtype=float), body)
        return jacp @ self.d.qvel

    def angular_momentum(self, point) -> np.ndarray:
        """Whole-robot angular momentum about a world point [kg m^2/s] (3,), and about the CoM.

        L_p = L_com + m (c - p) x v_c with MuJoCo's subtree quantities (mj_subtreeVel).
        """
        mujoco.mj_subtreeVel(self.m, self.d)
        b = self.root_body
        L_com = self.d.subtree_angmom[b].copy()
        r = self.d.subtree_com[b] - np.asarray(point)
        return L_com + self.mass * np.cross(r, self.d.subtree_linvel[b]), L_com

    def angular_momentum_bodies(self, point) -> np.ndarray:
        """Same as angular_momentum (first value), as an independent sum over bodies:
        sum_i m_i (c_i - p) x v_i + R_i I_i R_i^T w_i (used to check the subtree readout)."""
        m, d = self.m, self.d
        total = np.zeros(3)
        jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        for i in range(1, m.nbody):
            if m.body_rootid[i] != self.root_body:
                continue
            mujoco.mj_jacBodyCom(m, d, jacp, jacr, i)
            v, w = jacp @ d.qvel, jacr @ d.qvel
            R = d.ximat[i].reshape(3, 3)
            inertia = R @ np.diag(m.body_inertia[i]) @ R.T
            total += m.body_mass[i] * np.cross(d.xipos[i] - point, v) + inertia @ w
        return total


class World(WorldBase):
    """A planar robot on a slope in one MjData."""

    def __init__(self, model: mujoco.MjModel, robot: RobotConstants, task: PlanarTaskModel):
        self.task = task
        self._init_world(model, robot, task.torso_body)
        self._foot_geom_set = np.array(self.foot_geom)
        self._ik_data = mujoco.MjData(model)  # scratch for stand_pose (an MjData costs ~1 ms)
        self._pose_cache = {}  # slope -> nominal stand pose (IK warm start)

    # ------------------------------------------------------------------ stepping
    def step(self, ctrl) -> None:
        """One 1 ms tick with torques `ctrl` (nu,) [N m]."""
        d = self.d
        d.ctrl[:] = ctrl
        self._apply_push()
        mujoco.mj_step2(self.m, d)
        mujoco.mj_step1(self.m, d)
        if self.on_step is not None:
            self.on_step(d)

    # ------------------------------------------------------------------ contacts

    def non_foot_contact(self) -> bool:
        """Does any geom other than the feet touch the ground?"""
        ncon = self.d.ncon
        if ncon == 0:
            return False
        geoms = self.d.contact.geom[:ncon]
        other = np.where(geoms[:, 0] == self.floor_geom, geoms[:, 1], geoms[:, 0])
        return bool(np.any(~np.isin(other, self._foot_geom_set)))

    # ------------------------------------------------------------------ readout
    def contact_point(self, leg: int) -> np.ndarray:
        """World position of leg's contact point (see module docstring)."""
        return self.d.site_xpos[self.task.foot_site[leg]] - self.task.foot_radius[leg] * self.normal

    def base_pos(self) -> np.ndarray:
        """Base (hip) site world position [m]."""
        return self.d.site_xpos[self.task.base_site].copy()

    def torso_pitch(self) -> float:
        """Torso pitch about +y [rad], positive leaning forward."""
        return body_pitch(self.d.xmat[self.task.torso_body])

    READOUT = 15  # base (3), stance contact (3), L^y about it, L_com (3), CoM (3), pitch, finite

    def readout(self, stance: int, out: np.ndarray) -> None:
        """Fill out (READOUT,) after a step: base position, stance contact point, L^y about it
        [kg m^2/s], centroidal angular momentum (3,), CoM, torso pitch, 1.0 if the state is finite.
        The fast low level's C readout fills the same layout."""
        pc = self.contact_point(stance)
        L, L_com = self.angular_momentum(pc)
        out[0:3] = self.d.site_xpos[self.task.base_site]
        out[3:6] = pc
        out[6] = L[1]
        out[7:10] = L_com
        out[10:13] = self.d.subtree_com[self.root_body]
        out[13] = self.torso_pitch()
        out[14] = float(np.all(np.isfinite(self.d.qpos)) and np.all(np.isfinite(self.d.qvel)))

    # ------------------------------------------------------------------ poses
    def stand_pose(self, height: float, pitch: float, half_spread: float, x: float = 0.0, lift=(0.0, 0.0)):
        """Qpos of double support: base at horizontal x and `height` above the ground under it,
        torso `pitch`, contact points on the ground at x -/+ half_spread (left behind), flat
        feet parallel to the ground, each raised by lift[leg] [m] along z. Solved by Newton
        iterations on the task residual."""
        m = self.m
        guess = self._nominal_guess(x)
        d = self._ik_data
        d.qpos[:] = guess
        d.qpos[0] = x
        targets = [x, self.ground_height(x) + height, pitch]
        feet = [x - half_spread, x + half_spread]
        jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        for _ in range(50):
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            res, rows = [], []
            pb = d.site_xpos[self.task.base_site]
            mujoco.mj_jac(m, d, jacp, jacr, pb, self.task.torso_body)
            pitch_now = body_pitch(d.xmat[self.task.torso_body])
            res += [pb[0] - targets[0], pb[2] - targets[1], pitch_now - targets[2]]
            rows += [jacp[0].copy(), jacp[2].copy(), jacr[1].copy()]
            for leg in (0, 1):
                pc = d.site_xpos[self.task.foot_site[leg]] - self.task.foot_radius[leg] * self.normal
                mujoco.mj_jac(m, d, jacp, jacr, pc, self.task.foot_body[leg])
                res += [pc[0] - feet[leg], pc[2] - self.ground_height(feet[leg]) - lift[leg]]
                rows += [jacp[0].copy(), jacp[2].copy()]
                if self.task.flat_feet:
                    res.append(body_pitch(d.xmat[self.task.foot_body[leg]]) + self.alpha)
                    rows.append(jacr[1].copy())
            res = np.array(res)
            if np.max(np.abs(res)) < 1e-10:
                break
            dq = np.linalg.lstsq(np.array(rows), -res, rcond=None)[0]
            mujoco.mj_integratePos(m, d.qpos, dq, 1.0)
        else:
            raise RuntimeError(f"stand_pose did not converge (residual {np.max(np.abs(res)):.2e} m)")
        return d.qpos.copy()

    def _nominal_guess(self, x: float) -> np.ndarray:
        """Warm start: the nominal stand pose at this slope (a pure function of the slope and the
        robot's constants, cached, so results do not depend on earlier resets)."""
        cache = self._pose_cache
        if self.alpha not in cache:
            cache[self.alpha] = None  # solve from the IK seed once
            r = self.robot
            cache[self.alpha] = self.stand_pose(r.nominal_base_height, 0.0, r.stance_half_spread, 0.0)
        q = cache[self.alpha]
        return self._ik_guess() if q is None else q

    def _ik_guess(self) -> np.ndarray:
        """A knees-forward configuration that selects the human-like IK branch."""
        q = self.m.qpos0.copy()
        for name, value in self.robot.ik_seed.items():
            q[self.m.jnt_qposadr[mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_JOINT, name)]] = value
        return q
