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
        obs = td.get("observation").cpu().numpy().astype(float)
        info = td.get("info")
        phase = info.get("phase").cpu().numpy()[:, 0].astype(float)
        steps = info.get("step_count").cpu().numpy()[:, 0].astype(float)
        ep = info.get("episode_step").cpu().numpy()[:, 0]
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


def alip_planner_for(env) -> ALIPPlanner:
    """ALIPPlanner for a TaskSpaceEnv-like env (mass from its model, H and T from its gait)."""
    gait = env.cfg.gait
    return ALIPPlanner(ALIPPlannerConfig(
        mass=float(env.model.body_subtreemass[env.task.torso_body]), height=gait.nominal_height,
        step_duration=gait.step_duration, action_low=env.cfg.action_low, action_high=env.cfg.action_high))
