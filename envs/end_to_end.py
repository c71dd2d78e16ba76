"""EndToEndEnv: the joint-PD baseline in the style of Siekmann et al. 2020, natively batched.

One env step is one policy step at the HL rate (33.3 Hz, `ticks_per_step` = 30 ticks of 1 ms):
the action sets the motors' PD targets, and MuJoCo's own actuators run the PD at every 1 kHz
tick (the motors are turned into position servos: force = kp (q* - q) - kd qd, clamped to the
robot's torque limit; implicitfast integrates the damping implicitly). The reference gait (one
cycle of the project's ALIP planner + FL walking, `envs/reference_gait.py`) is indexed by a gait
clock phase phi that advances by dt / cycle_duration per step.

TensorDict contract (batch_size [N]; float32; nj = number of motors: 4 RABBIT, 6 Walker2D):

    action       (N, nj)  PD targets [rad], bounded to offset +/- action_half_range (offset: the
                          reference's mean joint angles), intersected with the joint ranges; with
                          action_residual, offsets [rad] in +/- action_half_range added to the
                          reference's joint angles at the step's end phase (targets clipped to
                          the joint ranges)
    observation  (N, 5 + 2 nj + 3)  base height above the ground under it [m], torso pitch [rad],
                          base vx, vz [m/s], pitch rate [rad/s], joint angles (nj) [rad], joint
                          velocities (nj) [rad/s], sin(2 pi phi), cos(2 pi phi), speed command [m/s]
    reward       (N, 1)  w . [r_orient, r_joint, r_vx]
    reward_terms/{r_orient, r_joint, r_vx} (N, 1)  in [0, 1]:
        r_orient = exp(-(pitch / sigma_pitch)^2): upright torso (Siekmann: orientation, 0.30)
        r_joint  = exp(-mean_j (q_j - q_ref_j(phi))^2 / sigma_joint^2) (Siekmann: joints, 0.20)
        r_vx     = exp(-((v_avg_x - vx_d) / sigma_v)^2), v_avg as in TaskSpaceEnv (Siekmann:
                   forward speed, 0.20). Siekmann's lateral-speed (0.20), drift (0.05) and spring
                   (0.05) terms have no planar counterpart; the default weights are his three
                   planar ones rescaled to sum to 1 (0.3, 0.2, 0.2) / 0.7.
    done, terminated, truncated (N, 1): as TaskSpaceEnv (|torso pitch| >= pitch_limit, base
                          height above the lower foot's contact < min_base_height, non-finite
                          state; truncated at episode_steps or a simulator failure)
    info/v_avg (N, 2), info/v_des (N, 2), info/base_pos (N, 3), info/phase (N, 1) clock phase,
    info/episode_step (N, 1), info/step_count (N, 1) touchdowns since reset (a foot seen in
    contact at the end of a step after a step seen without), info/saturated (N, 1) motors at
    their torque limit after the step, info/clipped (N, 1), info/non_foot_contact (N, 1) (at the
    end of the step), info/sim_failure (N, 1)

Speed commands, slopes, episode length, termination and the NaN-action error are those of
TaskSpaceEnv (envs/base.py). Reset ("reference" init, Siekmann's): the reference state at a
uniformly drawn clock phase, base x = 0, lowered or raised so the lower foot touches the ground,
plus Gaussian joint-angle and velocity noise; "stand" init: TaskSpaceEnv's double-support stand
pose (clock phase 0).
"""

from envs.base import WorldsEnv
from envs.config import INITS  # noqa: F401  (re-exported: the env's public names)
from envs.end_to_end_core import (  # noqa: F401  (re-exported: the env's public names)
    INFO_KEYS,
    REWARD_TERMS,
    EndToEndConfig,
    EndToEndCore,
    JointPDCore,
    make_position_servos,
)


class EndToEndEnv(EndToEndCore, WorldsEnv):
    """Batched joint-PD env (see the module docstring for the TensorDict contract): the numpy core
    (envs/end_to_end_core.py) under TorchRL's EnvBase."""

    def __init__(self, cfg: EndToEndConfig, device: str = "cpu"):
        model, obs_dim, low, high, window_s = self._prepare(cfg)
        WorldsEnv.__init__(self, cfg, obs_dim, low, high, window_s, device, model=model)
        self._init_joint_pd()
