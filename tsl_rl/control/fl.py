"""Task-space feedback linearization with the stance contact as a holonomic constraint.

Seed paper eqs. 4-5: M qdd + h = B u + J_c^T lambda, J_c qdd + Jdot_c qdot = 0. With outputs
y (tsl_rl.control.outputs) of relative degree 2 and the PD law

    y_ddot* = y_d_ddot + Kd (y_d_dot - y_dot) + Kp (y_d - y),

one square KKT system is solved for (qdd, u, lambda) each tick:

    [ M    -B  -J_c^T ] [qdd]   [ -h                     ]
    [ J_c   0    0    ] [ u ] = [ -Jdot_c qdot            ]
    [ J_y   0    0    ] [lam]   [ y_ddot* - Jdot_y qdot   ]

h = qfrc_bias - qfrc_passive. The stance contact is a point (x, z rows): for flat feet the stance
foot pitch is an output, so the ankle holds the foot flat and the modelled ground reaction has
no moment about the contact point (centre of pressure at the sole midpoint). Torques are clipped
to the actuator limits and clipped ticks are counted. A KKT system that cannot be solved (singular
or non-finite) gives zero torque and sets `last_fallback` (the env counts it in info/ll_fallback).
"""

from dataclasses import dataclass

import mujoco
import numpy as np

from tsl_rl.control.interface import PlanarLowLevel
from tsl_rl.control.outputs import PlanarOutputs, PlanarTaskModel


@dataclass(frozen=True)
class FLConfig:
    """PD gains per task-space output (pitch, height, swing x, swing z[, foot pitches])."""

    kp: tuple[float, ...]  # 1/s^2
    kd: tuple[float, ...]  # 1/s

    def __post_init__(self):
        if len(self.kp) != len(self.kd):
            raise ValueError(f"FLConfig: kp has {len(self.kp)} gains, kd has {len(self.kd)}")
        if min(self.kp) < 0 or min(self.kd) < 0:
            raise ValueError(f"FLConfig gains must be >= 0, got kp={self.kp} kd={self.kd}")


class FeedbackLinearization(PlanarLowLevel):
    """Reference (pure Python/numpy) FL controller for one planar robot model (the low-level
    interface: tsl_rl/control/interface.py)."""

    def __init__(self, model: mujoco.MjModel, task: PlanarTaskModel, cfg: FLConfig):
        if len(cfg.kp) != task.n_outputs:
            raise ValueError(f"FLConfig has {len(cfg.kp)} gains, the robot has {task.n_outputs} outputs")
        self.m, self.task = model, task
        self.outputs = PlanarOutputs(model, task)
        nv, nu = model.nv, model.nu
        self.nv, self.nu = nv, nu
        self.kp, self.kd = np.asarray(cfg.kp), np.asarray(cfg.kd)
        self.limit = np.asarray(task.torque_limit)
        n = nv + nu + 2
        self.A = np.zeros((n, n))
        self.b = np.zeros(n)
        for i, dof in enumerate(task.act_dof):
            self.A[dof, nv + i] = -1.0
        self.M = np.zeros((nv, nv))
        self.last_raw = np.zeros(nu)  # unclipped torques of the last call
        self.last_lambda = np.zeros(2)  # modelled contact force (x, z) [N]
        self.last_fallback = False  # the last call could not solve the KKT system (zero torque)

    def __call__(self, d: mujoco.MjData, stance: int, normal, y_d, yd_d, ydd_d):
        """Torques (nu,) for the current state and references; second value: saturated?"""
        nv, nu, A, b = self.nv, self.nu, self.A, self.b
        y, yd, Jy, Jdqd, Jc, Jcdqd = self.outputs.measure(d, stance, normal)
        mujoco.mj_fullM(self.m, d, self.M)
        a_star = np.asarray(ydd_d) + self.kd * (np.asarray(yd_d) - yd) + self.kp * (np.asarray(y_d) - y)
        A[:nv, :nv] = self.M
        A[:nv, nv + nu:] = -Jc.T
        A[nv:nv + 2, :nv] = Jc
        A[nv + 2:, :nv] = Jy
        b[:nv] = d.qfrc_passive - d.qfrc_bias
        b[nv:nv + 2] = -Jcdqd
        b[nv + 2:] = a_star - Jdqd
        try:
            x = np.linalg.solve(A, b)
            self.last_fallback = not np.all(np.isfinite(x))
        except np.linalg.LinAlgError:  # singular KKT (e.g. a non-finite state): zero torque, counted
            self.last_fallback = True
        if self.last_fallback:
            x = np.zeros_like(b)
        u = x[nv:nv + nu]
        self.last_raw[:] = u
        self.last_lambda[:] = x[nv + nu:]
        saturated = bool(np.any(np.abs(u) > self.limit))
        return np.clip(u, -self.limit, self.limit), saturated
