"""Task-space inverse dynamics (TSID) for a 3D biped with flat feet (Digit), after Del Prete et al.
2015 / Reher & Ames 2020: one QP per tick on a pinocchio twin (tsl_rl.control.pin_model), solved
with piqp's dense solver.

Reduced coordinates: the twin's joint couplings (Digit's tarsus = -knee) are eliminated, v = G nu,
so the QP never carries their constraint forces. Every non-base reduced coordinate must be
actuated (one motor each). Decision variables x = (nudot [nr], w [6 per stance foot]) with w the
contact wrench at the sole site in world axes (force, moment about the site):

    minimise   sum_k W_k |J_k G nudot + Jdot_k v - a*_k|^2 + reg |x|^2
    subject to M_r[base] nudot + h_r[base] = J_c,r[:, base]^T w          (floating-base dynamics)
               J_c G nudot + Jdot_c v = 0                                 (stance soles do not move)
               tau = M_r[act] nudot + h_r[act] - J_c,r[:, act]^T w       (eliminated)
               |tau_i| <= limit_i, toe pairs |T^T (tau_pitch, tau_roll)| <= motor limit
               in the sole frame: f_z >= f_min, |f_x|, |f_y| <= mu f_z,
               |m_x| <= half_width f_z, |m_y| <= half_length f_z, |m_z| <= mu half_width f_z

with M_r = G^T M G, h_r = G^T h, J_r = J G. Tasks k (PD + feed-forward accelerations a*):
torso orientation (3, world axes), base height (1), centre of mass x-y (2; weight com_xy, for
standing), swing sole position (3) and orientation (3), joint posture (nr - 6; arms strongly,
legs weakly). A solve that fails or returns non-finite values is retried once with a fresh solver
(if the failing one was updated from earlier ticks), then falls back to gravity-compensating
joint PD torques toward the posture reference, clipped (counted in n_fallbacks); a non-finite
state gets zero torque (also counted); it never raises.
"""

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import piqp

from tsl_rl.control.interface import STANCE_NAMES, SpatialLowLevel
from tsl_rl.control.pin_model import PinTwin

STANCE_MODES = (*STANCE_NAMES, "double")  # the interface's stance legs, then double support


COMPILED_QP_SOLVERS = {"proxqp": 0, "eiquadprog": 1}  # TSIDConfig.compiled_qp -> _fasttsid's solver id


@dataclass(frozen=True)
class TSIDConfig:
    """Gains [1/s^2, 1/s], weights and contact limits of the TSID."""

    kp_torso: float = 400.0
    kd_torso: float = 40.0
    kp_height: float = 400.0
    kd_height: float = 40.0
    kp_com: float = 100.0
    kd_com: float = 20.0
    kp_swing: float = 900.0
    kd_swing: float = 60.0
    kp_posture: float = 100.0
    kd_posture: float = 20.0
    w_torso: float = 1.0
    w_height: float = 1.0
    w_com_xy: float = 1.0  # 0 while walking (the HL policy places the feet instead)
    w_swing: float = 1.0
    w_arm_posture: float = 1e-1
    w_leg_posture: float = 1e-4
    # Conditioning: in single support ~2 leg directions and, in double support, the internal
    # wrench are held by no task. With w_reg = w_reg_wrench = 1e-7 the cost was flat there
    # (least Hessian eigenvalue 1e-7 of 4.6) and piqp at its 1e-6 tolerance was up to 3.3 N m
    # (ProxQP 12 N m) from a 1e-11 solve on walking ticks; with 1e-4 / 1e-5 piqp is within 0.011
    # N m and the ALIP walks are unchanged (bench/README.md). A leg posture weight of 1e-2 instead
    # conditions as well but pulls the legs to the flat-ground pose: the 10 deg uphill walk fell.
    w_reg: float = 1e-4  # regularisation of nudot [(rad/s^2)^-2]
    w_reg_wrench: float = 1e-5  # regularisation of the contact wrenches [N^-2]
    mu: float = 0.7  # floor friction (the Digit floor's 0.7, priority over the feet)
    friction_margin: float = 0.8  # cone, CoP and torsion bounds use margin x the true values
    # single support: centre of pressure within +/- (along, across) m of the sole centre. A
    # near-line foot keeps the stance ankle torque small, as the ALIP planner assumes: with the
    # whole sole (the QP then moves the CoP freely) Digit's ALIP walking widened its steps until
    # it fell at -0.3 and 0.8 m/s; with (0.03, 0.015) it walked all test speeds
    single_support_cop: tuple[float, float] = (0.03, 0.015)
    f_min: float = 5.0  # N, least normal force of a stance foot
    eps_abs: float = 1e-6
    eps_rel: float = 1e-6
    # the compiled TSID's ProxQP (tsl_rl/control/fast_tsid.py) stops on absolute KKT residuals; a
    # residual r leaves an error ~ r / (least Hessian eigenvalue) in the solution, so it needs a
    # tighter tolerance than piqp's 1e-6 (1e-7: torques within 3e-5 N m of a 1e-11 solve)
    prox_eps_abs: float = 1e-7
    max_iter: int = 200  # typical solves take 10-25 iterations; 1 in 10^4 standing ticks needed 123
    # the compiled TSID's QP solver (this Python TSID always uses piqp): "eiquadprog" (Goldfarb-Idnani
    # dual active set, the default since 2026-12-22: collection 6.75x the Python TSID's against
    # ProxQP's 4.28x, torques within 3e-7 N m median of piqp's; bench/README.md) or "proxqp"
    # (ProxQP's dense solver, warm-started per world and stance: every Digit run before that date)
    compiled_qp: str = "eiquadprog"

    def __post_init__(self):
        gains = (self.kp_torso, self.kd_torso, self.kp_height, self.kd_height, self.kp_com, self.kd_com,
                 self.kp_swing, self.kd_swing, self.kp_posture, self.kd_posture)
        weights = (self.w_torso, self.w_height, self.w_com_xy, self.w_swing, self.w_arm_posture,
                   self.w_leg_posture, self.w_reg, self.w_reg_wrench)
        if min(gains) < 0 or min(weights) < 0:
            raise ValueError(f"TSIDConfig gains and weights must be >= 0, got {self}")
        if self.compiled_qp not in COMPILED_QP_SOLVERS:
            raise ValueError(f"TSIDConfig.compiled_qp must be one of {sorted(COMPILED_QP_SOLVERS)}, "
                             f"got {self.compiled_qp!r}")
        if self.mu <= 0 or not 0 < self.friction_margin <= 1 or self.f_min < 0:
            raise ValueError(f"TSIDConfig: need mu > 0, 0 < friction_margin <= 1, f_min >= 0; got mu={self.mu}, "
                             f"friction_margin={self.friction_margin}, f_min={self.f_min}")


@dataclass
class TSIDTargets:
    """References of one tick (world frame, m, rad, s)."""

    torso_rpy: np.ndarray  # (3,) roll, pitch, yaw of the torso (intrinsic z-y-x: R = Rz Ry Rx)
    base_height: float  # z of the base site
    com_xy: np.ndarray | None = None  # (2,), tracked with weight w_com_xy
    swing_pos: np.ndarray | None = None  # (3,) sole centre of the swing foot
    swing_vel: np.ndarray | None = None
    swing_acc: np.ndarray | None = None
    swing_rot: np.ndarray | None = None  # (3, 3) sole orientation of the swing foot
    swing_xy_from_com: bool = False  # swing x, y (and rates) relative to the CoM; z stays world
    base_height_rate: float = 0.0


def rpy_matrix(rpy) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll)."""
    return pin.rpy.rpyToMatrix(float(rpy[0]), float(rpy[1]), float(rpy[2]))


class TaskSpaceID(SpatialLowLevel):
    """TSID for the robot of `twin` (the low-level interface: tsl_rl/control/interface.py).

    actuated_joints: joint names in actuator (ctrl) order; torque_limit: (nu,) N m; posture: (nq,)
    pinocchio configuration whose joint angles are the posture reference; toe_pairs: (pitch, roll)
    actuator indices whose torques pass through `toe_map` (2x2, d(pitch, roll)/d(motor A, B)) to
    motors limited to `toe_motor_limit`; sole_half_size: (half length x, half width y) of the sole.
    """

    def __init__(self, twin: PinTwin, cfg: TSIDConfig, actuated_joints, torque_limit, posture: np.ndarray,
                 foot_frames=("sole_l", "sole_r"), base_frame: str = "base", arm_joints=(), toe_pairs=(),
                 toe_map=None, toe_motor_limit: float = 0.0, sole_half_size=(0.1, 0.04)):
        self.twin, self.cfg = twin, cfg
        model = twin.model
        self.nv, self.G = model.nv, twin.G
        self.nr = self.G.shape[1]
        free = list(twin.free_v)
        if free[:6] != list(range(6)):
            raise ValueError("TSID expects a free-flyer base at v[0:6]")
        self.act_r = []  # reduced index of each actuator
        for name in actuated_joints:
            if not model.existJointName(name):
                raise ValueError(f"actuated joint {name!r} not in the pinocchio model")
            vi = int(model.joints[model.getJointId(name)].idx_v)
            if vi not in free:
                raise ValueError(f"actuated joint {name!r} is a coupled (dependent) joint")
            self.act_r.append(free.index(vi))
        if sorted(self.act_r) != list(range(6, self.nr)):
            raise ValueError(f"every non-base reduced coordinate needs one actuator; got {list(actuated_joints)}")
        self.nu = len(self.act_r)
        self.limit = np.asarray(torque_limit, float)
        if self.limit.shape != (self.nu,) or np.any(self.limit <= 0):
            raise ValueError(f"torque_limit needs {self.nu} positive entries, got {torque_limit}")
        self.feet = tuple(twin.frame_id(f) for f in foot_frames)
        self.base = twin.frame_id(base_frame)
        self.posture = np.asarray(posture, float)
        q_of_v = {int(model.joints[j].idx_v): int(model.joints[j].idx_q) for j in range(2, model.njoints)}
        self._qr = np.array([q_of_v[vi] for vi in free[6:]])  # q index of each reduced joint
        self.posture_v = np.zeros(self.nr)  # reduced joint reference (rad)
        self.posture_v[6:] = self.posture[self._qr]
        arm_r = set()
        for name in arm_joints:
            arm_r.add(free.index(int(model.joints[model.getJointId(name)].idx_v)))
        self.w_posture = np.array([cfg.w_arm_posture if k in arm_r else cfg.w_leg_posture for k in range(6, self.nr)])
        self.toe_pairs = [tuple(p) for p in toe_pairs]
        self.toe_T = np.asarray(toe_map, float).T if toe_pairs else np.zeros((2, 2))
        self.toe_motor_limit = float(toe_motor_limit)
        hx, hy = sole_half_size
        self.mu = cfg.friction_margin * cfg.mu
        self.cop = (cfg.friction_margin * hx, cfg.friction_margin * hy)
        self.solvers = {}
        self.n_solves = self.n_fallbacks = 0
        self.n_resetups = 0  # failed solves of an updated solver retried with a fresh one
        self.last_fallback = False
        self.last_wrench = np.zeros(12)
        self.a0 = np.zeros(self.nv)
        self._act = np.asarray(self.act_r)
        self._post_diag = (np.arange(6, self.nr), np.arange(6, self.nr))
        self._diag = {n: np.diag_indices(n) for n in (self.nr + 6, self.nr + 12)}
        self._reg = np.concatenate([np.full(self.nr, cfg.w_reg), np.full(12, cfg.w_reg_wrench)])
        self._Jt, self._rt, self._wt = np.zeros((12, self.nv)), np.zeros(12), np.zeros(12)
        self._modes = {}
        self._lower = np.tril_indices(self.nv, -1)

    def reset(self, world: int | None = None) -> None:
        """Forget the solvers (piqp's `update` keeps state from earlier solves, which changes
        later solutions at the tolerance level): envs call this on reset, so a run resumed from
        a checkpoint steps exactly as the uninterrupted one. The worlds share the solvers, so a
        reset of any world (`world`) forgets them all."""
        self.solvers = {}

    # ------------------------------------------------------------------ kinematics
    def _measure(self, q, v):
        model, data = self.twin.model, self.twin.data
        pin.computeAllTerms(model, data, q, v)  # M (upper), nle, joint Jacobians, com, Jcom
        pin.forwardKinematics(model, data, q, v, self.a0)  # accelerations with qdd = 0: Jdot v
        pin.updateFramePlacements(model, data)
        pin.centerOfMass(model, data, q, v, self.a0)
        M = data.M.copy()  # crba fills the upper triangle; mirror it (indices made once)
        M[self._lower] = M.T[self._lower]

        def frame(fid):
            J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
            a = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
            return J, np.concatenate([a.linear, a.angular])

        return M, data.nle.copy(), frame

    # ------------------------------------------------------------------ QP
    def _solver(self, mode, P, c, A, b, Gi, h):
        s = self.solvers.get(mode)
        if s is None:
            s = piqp.DenseSolver()
            st = s.settings
            st.verbose, st.compute_timings = False, False
            st.eps_abs, st.eps_rel, st.max_iter = self.cfg.eps_abs, self.cfg.eps_rel, self.cfg.max_iter
            s.setup(P, c, A, b, Gi, None, h, None, None)
            self.solvers[mode] = s
        else:
            s.update(P=P, c=c, A=A, b=b, G=Gi, h_u=h)
        return s

    def _mode(self, stance: str) -> dict:
        """Preallocated QP arrays and constant rows of one stance mode."""
        if stance in self._modes:
            return self._modes[stance]
        cfg, nr, nu = self.cfg, self.nr, self.nu
        feet = {"left": (0,), "right": (1,), "double": (0, 1)}[stance]
        nst = len(feet)
        nx = nr + 6 * nst
        mu, (cx, cy) = self.mu, self.cop if stance == "double" else cfg.single_support_cop
        C = np.zeros((11, 6))  # wrench cone in the sole frame, rows C w_local <= h
        C[0, 2] = -1.0  # -fz <= -f_min
        C[1, [0, 2]] = (1.0, -mu)
        C[2, [0, 2]] = (-1.0, -mu)
        C[3, [1, 2]] = (1.0, -mu)
        C[4, [1, 2]] = (-1.0, -mu)
        C[5, [3, 2]] = (1.0, -cy)  # m_x = p_y f_z
        C[6, [3, 2]] = (-1.0, -cy)
        C[7, [4, 2]] = (1.0, -cx)  # m_y = -p_x f_z
        C[8, [4, 2]] = (-1.0, -cx)
        C[9, [5, 2]] = (1.0, -mu * cy)
        C[10, [5, 2]] = (-1.0, -mu * cy)
        n_toe = 4 * len(self.toe_pairs)
        n_ineq = 2 * nu + n_toe + 11 * nst
        h = np.zeros(n_ineq)
        for i in range(nst):
            h[2 * nu + n_toe + 11 * i] = -cfg.f_min
        mode = dict(feet=feet, nst=nst, nx=nx, C=C, n_toe=n_toe,
                    P=np.zeros((nx, nx), order="F"), c=np.zeros(nx), A=np.zeros((6 + 6 * nst, nx), order="F"),
                    b=np.zeros(6 + 6 * nst), Gi=np.zeros((n_ineq, nx), order="F"), h=h,
                    At=np.zeros((nu, nx)), Jc=np.zeros((6 * nst, self.nv)), acc_c=np.zeros(6 * nst))
        self._modes[stance] = mode
        return mode

    def __call__(self, q, v, stance: str, targets: TSIDTargets):
        """Torques (nu,) in actuator order for pinocchio state (q, v); second value: a torque
        bound is active."""
        if stance not in STANCE_MODES:
            raise ValueError(f"stance must be one of {STANCE_MODES}, got {stance!r}")
        cfg, G, nr, nu = self.cfg, self.G, self.nr, self.nu
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):  # a diverged simulation: zero torque
            self.n_solves += 1
            self.n_fallbacks += 1
            self.last_fallback = True
            return np.zeros(nu), False
        md = self._mode(stance)
        nx = md["nx"]
        M, h, frame = self._measure(q, v)
        data = self.twin.data
        MG = M @ G
        Mr, hr = G.T @ MG, G.T @ h
        # tasks other than posture: rows of J (full coordinates), reference r, weight w
        Jt, rt, wt = self._Jt, self._rt, self._wt
        Jb, ab = frame(self.base)
        Rb = data.oMf[self.base].rotation
        Jt[0:3] = Jb[3:]
        rt[0:3] = cfg.kp_torso * pin.log3(rpy_matrix(targets.torso_rpy) @ Rb.T) - cfg.kd_torso * (Jb[3:] @ v) - ab[3:]
        wt[0:3] = cfg.w_torso
        Jt[3] = Jb[2]
        rt[3] = (cfg.kp_height * (targets.base_height - data.oMf[self.base].translation[2])
                 + cfg.kd_height * (targets.base_height_rate - Jb[2] @ v) - ab[2])
        wt[3] = cfg.w_height
        n = 4
        if targets.com_xy is not None and cfg.w_com_xy > 0:
            Jt[n:n + 2] = data.Jcom[:2]
            rt[n:n + 2] = (cfg.kp_com * (np.asarray(targets.com_xy) - data.com[0][:2]) - cfg.kd_com * data.vcom[0][:2]
                           - data.acom[0][:2])
            wt[n:n + 2] = cfg.w_com_xy
            n += 2
        if stance != "double" and targets.swing_pos is not None:
            sw = self.feet[1 if stance == "left" else 0]
            Js, asw = frame(sw)
            pos, rot = data.oMf[sw].translation.copy(), data.oMf[sw].rotation
            Js = Js.copy()
            vs = Js @ v
            if targets.swing_xy_from_com:
                Js[:2] -= data.Jcom[:2]
                asw[:2] -= data.acom[0][:2]
                vs[:2] -= data.vcom[0][:2]
                pos[:2] -= data.com[0][:2]
            vel = np.zeros(3) if targets.swing_vel is None else targets.swing_vel
            acc = np.zeros(3) if targets.swing_acc is None else targets.swing_acc
            Jt[n:n + 6] = Js
            rt[n:n + 3] = acc + cfg.kp_swing * (targets.swing_pos - pos) + cfg.kd_swing * (vel - vs[:3]) - asw[:3]
            R_d = rot if targets.swing_rot is None else targets.swing_rot
            rt[n + 3:n + 6] = cfg.kp_swing * pin.log3(R_d @ rot.T) - cfg.kd_swing * vs[3:] - asw[3:]
            wt[n:n + 6] = cfg.w_swing
            n += 6
        Jr = Jt[:n] @ G
        WJ = wt[:n, None] * Jr
        P, c = md["P"], md["c"]
        P[:] = 0.0
        P[:nr, :nr] = Jr.T @ WJ
        c[:] = 0.0
        c[:nr] = -(WJ.T @ rt[:n])
        # joint posture: reduced coordinates 6: (their Jacobian is the identity)
        qr = q[self._qr]
        vr = v[self.twin.free_v[6:]]
        r_post = cfg.kp_posture * (self.posture_v[6:] - qr) - cfg.kd_posture * vr
        P[self._post_diag] += self.w_posture
        c[6:nr] -= self.w_posture * r_post
        P[self._diag[nx]] += self._reg[:nx]
        # equalities: base dynamics and stance contacts
        Jc, acc_c = md["Jc"], md["acc_c"]
        for i, f in enumerate(md["feet"]):
            Jf, af = frame(self.feet[f])
            Jc[6 * i:6 * i + 6], acc_c[6 * i:6 * i + 6] = Jf, af
        Jcr = Jc @ G
        A, b = md["A"], md["b"]
        A[:6, :nr] = Mr[:6]
        A[:6, nr:] = -Jcr[:, :6].T
        A[6:, :nr] = Jcr
        b[:6], b[6:] = -hr[:6], -acc_c
        # torques tau = At x + bt (actuator order); inequality rows
        act = self._act
        At, Gi, hi = md["At"], md["Gi"], md["h"]
        At[:, :nr] = Mr[act]
        At[:, nr:] = -Jcr[:, act].T
        bt = hr[act]
        Gi[:nu], Gi[nu:2 * nu] = At, -At
        hi[:nu], hi[nu:2 * nu] = self.limit - bt, self.limit + bt
        k = 2 * nu
        for ip, ir in self.toe_pairs:  # motor torques T^T (tau_p, tau_r)
            Tm = self.toe_T @ At[[ip, ir]]
            tb = self.toe_T @ bt[[ip, ir]]
            Gi[k:k + 2], Gi[k + 2:k + 4] = Tm, -Tm
            hi[k:k + 2], hi[k + 2:k + 4] = self.toe_motor_limit - tb, self.toe_motor_limit + tb
            k += 4
        C = md["C"]
        for i, f in enumerate(md["feet"]):  # local wrench = blockdiag(R^T, R^T) w
            R = data.oMf[self.feet[f]].rotation
            col = nr + 6 * i
            Gi[k:k + 11, col:col + 3] = C[:, :3] @ R.T
            Gi[k:k + 11, col + 3:col + 6] = C[:, 3:] @ R.T
            k += 11
        self.n_solves += 1
        ok = False
        # a solver updated from earlier ticks that fails (piqp: max iterations) gets one fresh
        # setup on the same QP before the fallback: the carried solver state, not the QP, is what
        # fails there (a two-sided variant of this QP hit 200 iterations on an updated solver and
        # solved fresh in 17)
        for _ in range(2):
            fresh = stance not in self.solvers
            try:
                s = self._solver(stance, P, c, A, b, Gi, hi)
                ok = s.solve() == piqp.PIQP_SOLVED and bool(np.all(np.isfinite(s.result.x)))
            except (RuntimeError, ValueError):
                ok = False
            if ok:
                break
            self.solvers.pop(stance, None)  # the retry, or the next tick, starts fresh
            if fresh:
                break
            self.n_resetups += 1
        self.last_fallback = not ok
        if ok:
            x = s.result.x
            tau = At @ x + bt
            self.last_wrench[:] = 0.0
            for i, f in enumerate(md["feet"]):
                self.last_wrench[6 * f:6 * f + 6] = x[nr + 6 * i:nr + 6 * i + 6]
        else:
            self.n_fallbacks += 1
            tau = bt + cfg.kp_posture * (self.posture_v[act] - q[self._qr[act - 6]]) \
                - cfg.kd_posture * v[self.twin.free_v[act]]
            tau = np.nan_to_num(tau)
        tau = np.clip(tau, -self.limit, self.limit)
        saturated = bool(np.any(np.abs(tau) >= self.limit * (1 - 1e-6)))
        return tau, saturated
