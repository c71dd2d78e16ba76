"""SpatialEnv: the seed paper's HL task-space env for a 3D robot (Digit, or any robot registered with
SpatialParts: envs.register_spatial_env), natively batched over N worlds.

One env step is one HL step (33.3 Hz): the 4-d action goes to each world's 3D gait
(tsl_rl.gait3d), then `ticks_per_step` (30) ticks of TSID (tsl_rl.control.tsid, pinocchio +
piqp) and 1 kHz physics run.

Mirroring convention (one policy for both stance legs): observation and action are expressed in
the frame of a LEFT stance. With the right leg in stance, every lateral quantity is mirrored
about the sagittal (x-z) plane: y, e_vy, v_y^d and the action's p_sw_y change sign, and so does
L^x (angular momentum is a pseudo-vector: under y -> -y, L^x -> -L^x, L^y unchanged). The policy
thus always sees "left foot down, right foot swinging"; info/stance says which leg it really is.

TensorDict contract (batch_size [N]; float32):

    action       (N, 4)  (p_sw_x, p_sw_y [m]: landing point of the swing sole relative to the
                          CoM at touchdown, world horizontal axes, mirrored; torso pitch [rad];
                          height offset dh [m] of the base above the stance contact). Clipped to
                          the bounds (clipped entries counted in info/clipped); then p_sw_y is
                          clipped so the swing sole lands at least min_step_width beside the
                          stance sole, judged from the current CoM (the legs never cross;
                          counted in info/crossing_guard)
    observation  (N, 9)  s = (x, y, Lx, Ly, e_vx, e_vy, vx_d, vy_d, alpha) (tsl_rl.observation),
                          mirrored; x, y: CoM minus stance contact [m] (the CoM, not the base:
                          Digit's ALIP planner walks on it); L about the stance contact [kg m^2/s]
    reward       (N, 1)  w . [r_vx, r_vy, r_Lcom, r_a], w = (0.3, 0.3, 0.2, 0.2) (paper, Digit)
    reward_terms/{r_vx, r_vy, r_Lcom, r_a}  as TaskSpaceEnv's, with |L_com| the 3D centroidal
                          angular momentum and r_a on the (mirrored) actions
    done, terminated, truncated  terminated: |torso pitch| or |roll| >= pitch_limit, or base
                          height above the stance contact < min_base_height; truncated: episode_steps
                          or a simulator failure
    info/v_avg (N, 2), info/v_des (N, 2)  average base velocity over the last 2 T (a stride: the
                          lateral sway cancels) and the command (along the slope, lateral) [m/s]
    info/base_pos (N, 3), info/com_rel (N, 3) CoM minus stance contact (world), info/L_com (N, 3),
    info/phase, info/step_count, info/episode_step, info/stance (0 left, 1 right),
    info/saturated (TSID ticks with a torque bound active), info/clipped, info/non_foot_contact,
    info/ll_fallback (+ _episode; failed TSID solves), info/sim_failure: as TaskSpaceEnv's.
    info/dr_mass_scale, info/dr_friction, info/dr_torque_scale: the episode's domain-randomization
                          draws (1 when off)

Reset: the nominal stand (envs.world3d.SpatialWorld.stand), rotated with the ground for slopes,
left stance, and the lateral CoM velocity of the periodic ALIP gait at a left touchdown
(w d tanh(w T / 2) toward the left foot, d = half the stance width), so the first step is an
ordinary step; plus small joint-velocity noise. Commands (v_x, v_y) are drawn from speed_range and
speed_range_y (or speed_profile entries (t, v_x, v_y)); slopes from slope_range_deg.

Domain randomization (`randomization=RandomizationConfig(enabled=True)`, off by default; see
envs/randomization.py): every world simulates its own model copy redrawn at each reset (masses and
inertias, CoMs, damping, floor/foot friction, torque scale, actuation delay, observation noise).
The TSID keeps the nominal pinocchio twin, so every drawn quantity is unknown to the low level
(unlike the planar FL / ID-QP, which read the world's own mass matrix).
"""


from envs.base import WorldsEnv
from envs.spatial_core import (  # noqa: F401  (re-exported: the env's public names)
    INFO_KEYS,
    REWARD_TERMS,
    SpatialConfig,
    SpatialCore,
    tilt_about,
    torso_rpy,
)
from tsl_rl.control.interface import STANCE_NAMES  # noqa: F401  (re-exported: the env's public names)
from tsl_rl.observation import OBS_DIM


class SpatialEnv(SpatialCore, WorldsEnv):
    """Batched 3D HL task-space env (see the module docstring): the numpy core
    (envs/spatial_core.py) under TorchRL's EnvBase."""

    def __init__(self, cfg: SpatialConfig, device: str = "cpu"):
        WorldsEnv.__init__(self, cfg, OBS_DIM, cfg.action_low, cfg.action_high, 2 * cfg.gait.step_duration, device)
        self._init_spatial()
