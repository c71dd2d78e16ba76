"""Model-based HL planners with the HL policy's interface (observation -> task-space action).

ALIPPlanner: the one-step-ahead ALIP foot-placement controller of Gong & Grizzle 2021, plus a
step-to-step integral of the average-speed error added to the desired L at touchdown: plain ALIP
under-delivers L by 20-25 % on RABBIT (walking probe pitfall 5), and on Walker2D the speed that a
given L produces differs from the ALIP's, so the integral acts on the speed itself. Reads from the env's TensorDict:
observation (x, L^y, e_vx, v^d), info/phase, info/step_count, info/episode_step.

The ALIP state is the paper's observation: x is the *base* position relative to the contact and
H the nominal base height. On Walker2D (legs and feet are 84 % of the mass) the CoM swings with
the swing leg and a CoM-based ALIP prediction made the planner oscillate and fall at every
commanded speed; with the base it walks -0.5..0.5 m/s. RABBIT walks either way.
"""

from dataclasses import dataclass

import numpy as np
import torch

from tsl_rl import alip


def _planner_inputs(td):
    """(observation (N, 9), phase (N,), touchdowns (N,), episode step (N,)) as numpy from the
    env's TensorDict."""
    info = td.get("info")
    return (td.get("observation").cpu().numpy().astype(float),
            info.get("phase").cpu().numpy()[:, 0].astype(float),
            info.get("step_count").cpu().numpy()[:, 0].astype(float),
            info.get("episode_step").cpu().numpy()[:, 0])


@dataclass(frozen=True)
class ALIPPlannerConfig:
    """ALIP model and planner gains."""

    mass: float  # kg
    height: float  # m, H: nominal base height above the contact point
    step_duration: float  # s
    action_low: tuple[float, ...]
    action_high: tuple[float, ...]
    integral_gain: float = 0.5  # L_int += k m H (v_d - v_avg) per touchdown [dimensionless]
    integral_limit: float = 20.0  # kg m^2/s, anti-windup


class ALIPPlanner:
    """Callable on a TensorDict: writes `action` (N, 4). Keeps per-world integral state."""

    def __init__(self, cfg: ALIPPlannerConfig):
        self.cfg = cfg
        self.low, self.high = np.asarray(cfg.action_low), np.asarray(cfg.action_high)
        self.L_int = None
        self.last_steps = None

    def __call__(self, td):
        cfg = self.cfg
        obs, phase, steps, ep = _planner_inputs(td)
        n = obs.shape[0]
        if self.L_int is None or self.L_int.shape[0] != n:
            self.L_int, self.last_steps = np.zeros(n), np.zeros(n)
        new_ep = ep == 0
        self.L_int[new_ep], self.last_steps[new_ep] = 0.0, 0.0
        base_x, L, v_des = obs[:, 0], obs[:, 3], obs[:, 6]
        L_star = alip.periodic_L(v_des, cfg.step_duration, cfg.mass, cfg.height)
        touched = steps > self.last_steps
        e_v = obs[:, 4]  # v_avg - v_d over the last T
        self.L_int[touched] -= cfg.integral_gain * cfg.mass * cfg.height * e_v[touched]
        self.L_int = np.clip(self.L_int, -cfg.integral_limit, cfg.integral_limit)
        self.last_steps = steps
        t_rem = np.maximum(cfg.step_duration * (1.0 - phase), 0.0)
        L_end = alip.predict_end_of_step_L(base_x, L, t_rem, cfg.mass, cfg.height)
        # next contact relative to the base at touchdown
        u = alip.foot_placement(L_end, L_star + self.L_int, cfg.step_duration, cfg.mass, cfg.height)
        action = np.zeros((n, 4))
        action[:, 0] = u  # landing relative to the base
        action = np.clip(action, self.low, self.high)
        td.set("action", torch.as_tensor(action, dtype=torch.float32, device=td.device))
        return td


def alip_planner_for(env, **overrides):
    """The ALIP planner of `env`, from what the env declares (its `alip_parameters()`: the model's
    dimension, mass, H, T, bounds ...): ALIPPlanner for a planar task-space env, ALIP3DPlanner for
    a 3D one. overrides: other fields of the planner's config (e.g. integral_gain)."""
    params = _alip_parameters(env)
    dims = params.pop("dims")
    if dims == 3:
        return ALIP3DPlanner(ALIP3DPlannerConfig(**params, **overrides))
    if dims != 2:
        raise ValueError(f"alip_parameters()['dims'] must be 2 or 3, got {dims!r}")
    return ALIPPlanner(ALIPPlannerConfig(**params, **overrides))


def _alip_parameters(env) -> dict:
    base = getattr(env, "base_env", env)  # a TransformedEnv's wrapped env
    if not hasattr(base, "alip_parameters"):
        raise TypeError(f"{type(base).__name__} declares no alip_parameters(): the ALIP planner drives task-space "
                        "envs (e.g. 'rabbit', 'walker2d', 'digit'), not joint-level ones")
    return dict(base.alip_parameters())


@dataclass(frozen=True)
class ALIP3DPlannerConfig:
    """3D ALIP model (CoM state) and planner gains for the mirrored 3D env (envs/spatial_env.py)."""

    mass: float  # kg
    height: float  # m, H: CoM height above the contact
    step_duration: float  # s
    step_width: float  # m, lateral foot separation of the periodic gait at v_y = 0
    action_low: tuple[float, ...]
    action_high: tuple[float, ...]
    integral_gain: float = 0.5  # per touchdown, as ALIPPlannerConfig's, sagittal and lateral
    integral_limit: float = 30.0  # kg m^2/s
    accel_limit: float = 0.5  # m/s^2: the planner's speed reference follows commands at most this fast
    min_width: float = 0.12  # m, landing at least this far beside the stance contact (predicted)
    hl_period: float = 0.03  # s


class ALIP3DPlanner:
    """Sagittal and lateral one-step-ahead ALIP foot placement (Gong & Grizzle 2021) on the
    mirrored observation (left stance: the right foot swings, p_sw_y < 0).

    Lateral: L~ = -L^x (so that L~ = m H y_dot like the sagittal L^y = m H x_dot); the periodic
    gait of step width W ends a right stance with L~ = +m H w (W/2) tanh(w T/2) (CoM moving
    left, toward the coming left stance) and a left stance with its negative, plus the sagittal
    formula's periodic L for v_y. Integrals of the speed errors (world frame) are added to both
    desired L at each touchdown. Reads observation, info/phase, info/step_count,
    info/episode_step and info/stance; writes `action` (N, 4).
    """

    def __init__(self, cfg: ALIP3DPlannerConfig):
        self.cfg = cfg
        self.low, self.high = np.asarray(cfg.action_low), np.asarray(cfg.action_high)
        self.state = None  # per world: L_int_x, L_int_y (world), last steps, v_ref x, v_ref y (world)

    def __call__(self, td):
        cfg = self.cfg
        obs, phase, steps, ep = _planner_inputs(td)
        new_ep = ep == 0
        sign = np.where(td.get("info").get("stance").cpu().numpy()[:, 0] > 0.5, -1.0, 1.0)  # mirror factor
        n = obs.shape[0]
        if self.state is None or self.state.shape[0] != n:
            self.state = np.zeros((n, 5))
        st = self.state
        st[new_ep] = 0.0
        m, H, T = cfg.mass, cfg.height, cfg.step_duration
        x, y, Lx, Ly = obs[:, 0], obs[:, 1], obs[:, 2], obs[:, 3]
        e_vx, e_vy = obs[:, 4], sign * obs[:, 5]  # world frame
        vd_x, vd_y = obs[:, 6], sign * obs[:, 7]
        touched = steps > st[:, 2]
        # speed errors against the rate-limited reference (not the raw command: no wind-up
        # while the reference ramps)
        ex, ey = e_vx + vd_x - st[:, 3], e_vy + vd_y - st[:, 4]
        st[touched, 0] -= cfg.integral_gain * m * H * ex[touched]
        st[touched, 1] -= cfg.integral_gain * m * H * ey[touched]
        st[:, :2] = np.clip(st[:, :2], -cfg.integral_limit, cfg.integral_limit)
        st[:, 2] = steps
        dv = cfg.accel_limit * cfg.hl_period
        st[:, 3] += np.clip(vd_x - st[:, 3], -dv, dv)
        st[:, 4] += np.clip(vd_y - st[:, 4], -dv, dv)
        t_rem = np.maximum(T * (1.0 - phase), 0.0)
        w = alip.omega(H)
        xT, LyT = alip.propagate(x, Ly, t_rem, m, H)
        yT, LtT = alip.propagate(y, -Lx, t_rem, m, H)
        L_des_x = alip.periodic_L(st[:, 3], T, m, H) + st[:, 0]
        # mirrored frame: the right foot lands next; its stance ends with L~ > 0 at v_y = 0
        L_des_y = (m * H * w * (cfg.step_width / 2) * np.tanh(w * T / 2)
                   + sign * (alip.periodic_L(st[:, 4], T, m, H) + st[:, 1]))
        ux = alip.foot_placement(LyT, L_des_x, T, m, H)
        uy = alip.foot_placement(LtT, L_des_y, T, m, H)
        uy = np.minimum(uy, -yT - cfg.min_width)  # land min_width right of the stance contact
        action = np.zeros((n, 4))
        action[:, 0], action[:, 1] = ux, uy
        action = np.clip(action, self.low, self.high)
        td.set("action", torch.as_tensor(action, dtype=torch.float32, device=td.device))
        return td


def alip3d_planner_for(env, **overrides) -> ALIP3DPlanner:
    """ALIP3DPlanner for a 3D task-space env (a SpatialEnv-like one); overrides: other
    ALIP3DPlannerConfig fields."""
    params = _alip_parameters(env)
    if params.pop("dims") != 3:
        raise ValueError(f"alip3d_planner_for needs a 3D task-space env, got {type(env).__name__}")
    return ALIP3DPlanner(ALIP3DPlannerConfig(**params, **overrides))
