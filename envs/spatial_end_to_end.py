"""SpatialEndToEndEnv: the joint-PD baseline in the style of Siekmann et al. 2020 for a 3D robot
(Digit, or any robot registered with SpatialParts and a recorded reference gait:
envs.register_end_to_end_env), natively batched (the planar robots' twin is envs/end_to_end.py;
this one shares its servo model, reward shapes and clock, with the 3D state, lateral commands and
floating base). The numbers below are Digit's (20 motors: a robot with nu motors observes
obs_dim(nu) = 15 + 2 nu).

One env step is one policy step at the HL rate (33.3 Hz, `ticks_per_step` = 30 ticks of 1 ms): the
action sets the 20 motors' PD targets and MuJoCo's actuators run the PD at every tick (position
servos, force clamped to the motor's torque limit: envs.end_to_end.make_position_servos). The
reference gait is one cycle of Digit walking forward at 0.8 m/s under the project's 3D ALIP
planner + TSID (`python recipes/make_reference_gait.py --robot digit`), indexed by a clock phase
phi that advances by dt / cycle_duration per step. No pinocchio, no QP: a step costs the physics.

TensorDict contract (batch_size [N]; float32; nj = 20 motors in actuator order):

    action       (N, 20)  PD targets [rad], bounded to offset +/- action_half_range (offset: the
                          reference's mean motor angles), intersected with the joint ranges; with
                          action_residual, offsets in +/- action_half_range added to the
                          reference's angles at the step's end phase (clipped to the joint ranges)
    observation  (N, 55)  base height above the ground under it [m], base quaternion (w x y z),
                          base linear velocity (world) [m/s], base angular velocity (base frame)
                          [rad/s], motor joint angles (20) [rad] and velocities (20) [rad/s],
                          sin(2 pi phi), cos(2 pi phi), speed command (v_x, v_y) [m/s]
    reward       (N, 1)  w . [r_orient, r_joint, r_vx, r_vy], each in [0, 1]:
        r_orient = exp(-(roll^2 + pitch^2 + yaw^2) / sigma_orient^2) (Siekmann: orientation, 0.30)
        r_joint  = exp(-mean_j (q_j - q_ref_j(phi))^2 / sigma_joint^2) over the motors (joints, 0.20)
        r_vx, r_vy = exp(-((v_avg - v_d) / sigma_v)^2) per axis, v_avg as in SpatialEnv (forward
                   speed 0.20; his lateral term exp(-|v_y|) 0.20 becomes tracking of the commanded
                   v_y). His drift (0.05) and spring (0.05) terms are left out (v_y tracking covers
                   the drift; the reduced model's springs are rigid): weights (0.3, 0.2, 0.2, 0.2) / 0.9
    done, terminated, truncated (N, 1): as SpatialEnv (|torso roll| or |pitch| >= pitch_limit, base
                          height above the lower sole < min_base_height, non-finite state;
                          truncated at episode_steps or a simulator failure)
    info/v_avg (N, 2), info/v_des (N, 2), info/base_pos (N, 3), info/phase (N, 1) clock phase,
    info/episode_step, info/step_count (touchdowns since reset: a foot in contact at the end of a
    step after a step without), info/saturated (motors at their torque limit after the step),
    info/clipped, info/non_foot_contact, info/sim_failure (N, 1)

Commands (v_x, v_y) from speed_range x speed_range_y (or speed_profile entries (t, v_x, v_y)),
slopes from slope_range_deg, pushes, episode length and the NaN/shape action errors are SpatialEnv's.
With reference_speeds the reference is the blend at the command's v_x, or with reference_speed_rate
> 0 (m/s^2) at v_ref, which follows the command at most that fast (set to it at a reset).
Reset ("reference" init, Siekmann's): the reference state at a uniformly drawn clock phase, base at
x = 0 (the reference's lateral sway kept), lowered or raised so the lower sole touches the ground
(on a slope: the ground under it), motor-angle and velocity noise, the model's joint equalities
(Digit's tarsus = -knee) restored; "stand": SpatialEnv's nominal stand (clock phase 0).
"""

from envs.base import WorldsEnv
from envs.spatial_end_to_end_core import (  # noqa: F401  (re-exported: the env's public names)
    GAIN_ERROR_RAD,
    INFO_KEYS,
    REWARD_TERMS,
    SpatialEndToEndConfig,
    SpatialEndToEndCore,
    default_gains,
    obs_dim,
)


class SpatialEndToEndEnv(SpatialEndToEndCore, WorldsEnv):
    """Batched joint-PD env for a 3D robot (see the module docstring for the TensorDict contract):
    the numpy core (envs/spatial_end_to_end_core.py) under TorchRL's EnvBase."""

    def __init__(self, cfg: SpatialEndToEndConfig, device: str = "cpu"):
        model, low, high, window_s = self._prepare(cfg)
        WorldsEnv.__init__(self, cfg, obs_dim(model.nu), low, high, window_s, device, model=model)
        self._init_joint_pd()
