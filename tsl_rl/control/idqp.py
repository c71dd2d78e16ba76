"""Inverse-dynamics QP (ID-QP) low level for the planar robots (the basic formulation of Reher &
Ames 2020), solved each tick with piqp's dense solver.

Decision variables x = (qdd [nv], u [nu], lambda [2 or 3]); lambda is the stance contact force
(world x, z) at the same contact point as FL's holonomic constraint (tsl_rl.control.fl), plus,
for flat feet with IDQPConfig.cop_constraint, the contact moment tau about +y at the sole midpoint:

    minimise   1/2 |J_y qdd + Jdot_y qdot - y_ddot*|^2_W + 1/2 (w_qdd |qdd|^2 + w_u |u|^2 + w_f |lambda|^2)
    subject to M qdd + h = B u + J_c^T lambda                 (dynamics, h = bias - passive)
               J_c qdd + Jdot_c qdot = 0                      (stance contact holds; flat feet:
                                                               position and foot pitch)
               -u_max <= u <= u_max                           (torque bounds)
               n . lambda >= f_min                            (unilateral normal force)
               |t . lambda| <= mu n . lambda                  (friction cone; exact in the plane)
               |tau| <= margin l n . lambda                   (cop_constraint: centre of pressure
                                                               within +/- l of the sole midpoint)

With cop_constraint the stance-foot pitch is held by the contact constraint, so its output row gets no
weight in the cost (FL tracks it with the ankle instead and never models the ground moment; a
foot that would need more moment than its sole can give rolls on heel or toe).

FLAT_FOOT_IDQP is the flat-foot formulation with a 2 cm CoP bound: a near-line foot keeps the
ankle moment small (the ALIP planner assumes none) while the contact constraint still holds the
foot flat. Measured on Walker2D (results/walking_core.md, 2026-12-12): the ALIP planner (integral
gain 0.3) walks -0.5..0.5 m/s within 0.044 m/s, and the FL-trained policy tracks SWEEP without a
fall at 1.18-1.30x its FL RMSE with both gain sets; the whole sole (cop_bound 0) tracked -0.5 m/s
at 0.134 m/s, and bounds of 2-5 mm let the policy fall once.

with y_ddot* the same PD law on the same outputs as FL, n the ground normal and t the tangent in
the sagittal plane. Without active inequalities the optimum is FL's solution (the equalities
leave exactly n_outputs free directions) up to the small regularisation.

A solve that does not reach piqp's `solved` status falls back to FL's torques clipped to the
limits (the same KKT system without inequalities, least squares; zero torque if even that
fails, e.g. on a non-finite state); the fallback is counted (`n_fallbacks`) and
reported per HL step by the env (info/ll_fallback). It never raises inside an episode.
"""

from dataclasses import dataclass

import mujoco
import numpy as np
import piqp

from tsl_rl.control.interface import PlanarLowLevel
from tsl_rl.control.outputs import PlanarOutputs, PlanarTaskModel


@dataclass(frozen=True)
class IDQPConfig:
    """ID-QP weights and limits (the PD gains are FLConfig's, shared with FL)."""

    output_weights: tuple[float, ...] = ()  # W per output; () = 1 for each
    w_qdd: float = 1e-6  # regularisation of qdd [(rad/s^2)^-2]
    w_u: float = 1e-6  # regularisation of torques [(N m)^-2]
    w_force: float = 1e-8  # regularisation of the contact force [N^-2]
    mu: float = 0.0  # friction coefficient; 0 = the model's (max of floor and foot geoms)
    friction_margin: float = 0.9  # the cone uses margin * mu; the CoP bound margin * l
    f_min: float = 1.0  # N, least normal force of the stance foot
    torque_scale: float = 1.0  # bounds are torque_scale * the actuator limits
    # flat feet: model the contact moment with its centre-of-pressure bound (off: the paper's basic
    # formulation, a point force at the sole midpoint and the stance foot pitch as an output).
    # With it, some ticks near the CoP bound need a few hundred piqp iterations: 60 at 1e-7 fell
    # back on 5 % of Walker2D's ticks, 300 at 1e-5 on 1 of 3,000 (ALIP planner, 0.3 m/s)
    cop_constraint: bool = False
    cop_bound: float = 0.0  # m, |CoP - sole midpoint| bound; 0 = friction_margin x the sole half length
    eps_abs: float = 1e-7
    eps_rel: float = 1e-7
    max_iter: int = 60

    def __post_init__(self):
        if min(self.w_qdd, self.w_u, self.w_force) < 0 or any(w < 0 for w in self.output_weights):
            raise ValueError(f"IDQPConfig weights must be >= 0, got {self}")
        if self.mu < 0 or not 0 < self.friction_margin <= 1 or self.f_min < 0:
            raise ValueError(f"IDQPConfig: need mu >= 0, 0 < friction_margin <= 1, f_min >= 0; got mu={self.mu}, "
                             f"friction_margin={self.friction_margin}, f_min={self.f_min}")
        if self.cop_bound < 0:
            raise ValueError(f"IDQPConfig.cop_bound must be >= 0 m, got {self.cop_bound}")
        if not 0 < self.torque_scale <= 1:
            raise ValueError(f"IDQPConfig.torque_scale must be in (0, 1], got {self.torque_scale}")


FLAT_FOOT_IDQP = IDQPConfig(cop_constraint=True, cop_bound=0.02, max_iter=300, eps_abs=1e-5, eps_rel=1e-5)


def model_friction(model: mujoco.MjModel, task: PlanarTaskModel, floor_geom: int, foot_geom) -> float:
    """Sliding friction MuJoCo uses between the floor and the feet (max of the two geoms)."""
    return float(min(max(model.geom_friction[floor_geom, 0], model.geom_friction[g, 0]) for g in foot_geom))


def foot_half_length(model: mujoco.MjModel, foot_geom) -> float:
    """Half the sole length [m] of flat feet: a capsule's half segment or a box's half x size
    (the least over the feet)."""
    sizes = []
    for g in foot_geom:
        kind = model.geom_type[g]
        if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
            sizes.append(float(model.geom_size[g, 1]))
        elif kind == mujoco.mjtGeom.mjGEOM_BOX:
            sizes.append(float(model.geom_size[g, 0]))
        else:
            raise ValueError(f"flat-foot geom {g} is neither a capsule nor a box (type {int(kind)})")
    return min(sizes)


class InverseDynamicsQP(PlanarLowLevel):
    """ID-QP controller for one planar robot model; call like FeedbackLinearization (the low-level
    interface: tsl_rl/control/interface.py). Flat feet
    need `sole_half_length` [m] > 0 (see foot_half_length)."""

    def __init__(self, model: mujoco.MjModel, task: PlanarTaskModel, kp, kd, cfg: IDQPConfig, mu: float,
                 sole_half_length: float = 0.0):
        n_y = task.n_outputs
        if len(kp) != n_y or len(kd) != n_y:
            raise ValueError(f"ID-QP needs {n_y} gains per PD vector, got kp={kp}, kd={kd}")
        if cfg.output_weights and len(cfg.output_weights) != n_y:
            raise ValueError(f"IDQPConfig.output_weights needs {n_y} entries, got {cfg.output_weights}")
        if mu <= 0:
            raise ValueError(f"friction coefficient must be > 0, got {mu}")
        flat = task.flat_feet and cfg.cop_constraint
        if flat and not sole_half_length > 0:
            raise ValueError(f"the CoP constraint needs sole_half_length > 0 m, got {sole_half_length}")
        self.m, self.task, self.cfg = model, task, cfg
        self.outputs = PlanarOutputs(model, task)
        nv, nu = model.nv, model.nu
        self.nc = 3 if flat else 2  # contact rows: x, z (, foot pitch)
        self.nv, self.nu, self.nx = nv, nu, nv + nu + self.nc
        self.kp, self.kd = np.asarray(kp, float), np.asarray(kd, float)
        self.W = np.asarray(cfg.output_weights or (1.0,) * n_y, float).copy()
        if flat:
            self.W[5] = 0.0  # stance foot pitch: held by the contact constraint
        self.cop = cfg.cop_bound or cfg.friction_margin * sole_half_length
        self.mu = cfg.friction_margin * mu
        self.limit = cfg.torque_scale * np.asarray(task.torque_limit, float)
        nx = self.nx
        self.B = np.zeros((nv, nu))
        for i, dof in enumerate(task.act_dof):
            self.B[dof, i] = 1.0
        self.M = np.zeros((nv, nv))
        nc = self.nc
        self.A = np.zeros((nv + nc, nx), order="F")
        self.A[:nv, nv:nv + nu] = -self.B
        self.b = np.zeros(nv + nc)
        self.P = np.zeros((nx, nx), order="F")
        self.reg = np.concatenate([np.full(nv, cfg.w_qdd), np.full(nu, cfg.w_u), np.full(nc, cfg.w_force)])
        self.c = np.zeros(nx)
        self.G = np.zeros((3 + 2 * (nc - 2), nx), order="F")
        self.h_u = np.zeros(self.G.shape[0])
        self.h_u[0] = -cfg.f_min
        self.Jc = np.zeros((nc, nv))
        self.x_l = np.full(nx, -np.inf)
        self.x_u = np.full(nx, np.inf)
        self.x_l[nv:nv + nu], self.x_u[nv:nv + nu] = -self.limit, self.limit
        self.solver = None
        self.n_solves = self.n_fallbacks = 0
        self.last_fallback = False
        self.last_raw = np.zeros(nu)
        self.last_lambda = np.zeros(nc)

    def _new_solver(self):
        s = piqp.DenseSolver()
        st = s.settings
        st.verbose = False
        st.compute_timings = False
        st.eps_abs, st.eps_rel, st.max_iter = self.cfg.eps_abs, self.cfg.eps_rel, self.cfg.max_iter
        s.setup(self.P, self.c, self.A, self.b, self.G, None, self.h_u, self.x_l, self.x_u)
        return s

    def __call__(self, d: mujoco.MjData, stance: int, normal, y_d, yd_d, ydd_d):
        """Torques (nu,) for the current state and references; second value: a torque bound is
        active (ID-QP never exceeds it)."""
        nv, nu = self.nv, self.nu
        y, yd, Jy, Jdqd, Jc2, Jc2dqd = self.outputs.measure(d, stance, normal)
        Jc = self.Jc
        Jc[:2] = Jc2
        Jcdqd = Jc2dqd
        if self.nc == 3:  # stance foot pitch rate row of the outputs (index 5)
            Jc[2] = Jy[5]
            Jcdqd = np.append(Jc2dqd, Jdqd[5])
        mujoco.mj_fullM(self.m, d, self.M)
        a_star = np.asarray(ydd_d) + self.kd * (np.asarray(yd_d) - yd) + self.kp * (np.asarray(y_d) - y)
        r = a_star - Jdqd
        WJ = self.W[:, None] * Jy
        P, A, b, G = self.P, self.A, self.b, self.G
        P[:] = 0.0
        P[:nv, :nv] = Jy.T @ WJ
        P[np.diag_indices(self.nx)] += self.reg
        self.c[:] = 0.0
        self.c[:nv] = -(WJ.T @ r)
        A[:nv, :nv] = self.M
        A[:nv, nv + nu:] = -Jc.T
        A[nv:, :nv] = Jc
        A[nv:, nv:] = 0.0
        b[:nv] = d.qfrc_passive - d.qfrc_bias
        b[nv:] = -Jcdqd
        n = np.array([normal[0], normal[2]])
        t = np.array([n[1], -n[0]])
        f = nv + nu
        G[0, f:f + 2] = -n
        G[1, f:f + 2] = t - self.mu * n
        G[2, f:f + 2] = -t - self.mu * n
        if self.nc == 3:  # |tau| <= cop n . f
            G[3, f:f + 2], G[3, f + 2] = -self.cop * n, 1.0
            G[4, f:f + 2], G[4, f + 2] = -self.cop * n, -1.0
        self.n_solves += 1
        try:
            if self.solver is None:
                self.solver = self._new_solver()
            else:
                self.solver.update(P=P, c=self.c, A=A, b=b, G=G, h_u=self.h_u)
            status = self.solver.solve()
            ok = status == piqp.PIQP_SOLVED
            x = self.solver.result.x if ok else None
            ok = ok and bool(np.all(np.isfinite(x)))
        except (RuntimeError, ValueError):
            self.solver, ok = None, False  # rebuilt next tick
        self.last_fallback = not ok
        if ok:
            u = np.clip(x[nv:nv + nu], -self.limit, self.limit)  # removes solver tolerance only
            self.last_lambda[:] = x[f:]
        else:
            self.n_fallbacks += 1
            u = self._fallback(Jy, r, Jc, Jcdqd, d)
        self.last_raw[:] = u
        saturated = bool(np.any(np.abs(u) >= self.limit * (1 - 1e-6)))
        return u, saturated

    def _fallback(self, Jy, r, Jc, Jcdqd, d):
        """FL's torques (square KKT without inequalities, least squares) clipped to the limits."""
        nv, nu = self.nv, self.nu
        nc = self.nc
        K = np.zeros((nv + nc + len(r), self.nx))
        K[:nv + nc] = self.A
        K[nv + nc:, :nv] = Jy
        rhs = np.concatenate([self.b, r])
        try:
            x = np.linalg.lstsq(K, rhs, rcond=None)[0]
        except np.linalg.LinAlgError:  # non-finite state: zero torque
            x = np.zeros(self.nx)
        self.last_lambda[:] = x[nv + nu:]
        return np.clip(np.nan_to_num(x[nv:nv + nu]), -self.limit, self.limit)
