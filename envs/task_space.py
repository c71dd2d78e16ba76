"""TaskSpaceEnv: the HL environment of the seed paper, natively batched over N MuJoCo worlds.

One env step is one HL step (33.3 Hz): the 4-d task-space action goes to each world's gait, then
`ticks_per_step` (30) ticks of 1 kHz low-level control and physics run.

TensorDict contract (batch_size [N]; every float is float32 on the env's device):

    action                     (N, 4)  (p_sw_x(T) [m], p_sw_y(T) [m], torso pitch [rad],
                                        height offset [m]); clipped to the robot's bounds
                                        (clipped entries are counted in info/clipped)
    observation                (N, 9)  s = (x, y, Lx, Ly, e_vx, e_vy, vx_d, vy_d, alpha), see
                                        tsl_rl.observation (planar robots: lateral entries 0)
    reward                     (N, 1)  w . [r_vx, r_vy, r_Lcom, r_a]
    reward_terms/{r_vx, r_vy, r_Lcom, r_a}  (N, 1)  unweighted terms in [0, 1]:
        r_vx = exp(-((v_avg_x - vx_d) / sigma_v)^2), v in m/s, sigma_v = speed_reward_scale
        r_vy = exp(-((v_avg_y - vy_d) / sigma_v)^2), v in m/s  (the paper: sigma_v = 1 m/s)
        r_Lcom = exp(-|L_CoM|^2), L_CoM the centroidal angular momentum in kg m^2/s
        r_a = exp(-|a_k - a_{k-1}|^2), clipped actions in their units (m, m, rad, m)
    done, terminated, truncated (N, 1) bool; terminated: |torso pitch| >= pitch_limit or base
                                        height above the stance contact < min_base_height;
                                        truncated: episode_steps HL steps (300 = 9 s), or a
                                        simulator failure (info/sim_failure)
    info/v_avg       (N, 2)  average base velocity over the last T (along the slope, lateral) [m/s]
    info/v_des       (N, 2)  speed command (along the slope, lateral) [m/s] (= observation 6:8)
    info/base_pos    (N, 3)  base (hip) world position [m]
    info/com_x       (N, 1)  CoM x relative to the stance contact point [m]
    info/com_z       (N, 1)  CoM height above the stance contact point [m]
    info/L_com       (N, 1)  centroidal angular momentum, pitch (y) component [kg m^2/s]
    info/phase       (N, 1)  time since touchdown / T
    info/step_count  (N, 1)  touchdowns since reset
    info/episode_step (N, 1) HL steps since reset
    info/L_touchdown (N, 1)  L^y about the new contact right after the last touchdown [kg m^2/s]
    info/saturated   (N, 1)  LL ticks of this HL step with clipped (FL) or bound-active (ID-QP) torques
    info/clipped     (N, 1)  action entries clipped at this step
    info/non_foot_contact (N, 1) ticks of this HL step where a non-foot geom touched the ground
    info/slip        (N, 1)  largest stance-foot slip of a finished stance this episode [m]
    info/ll_fallback (N, 1)  LL ticks of this HL step where the ID-QP solve failed and the
                             documented fallback torque was used (always 0 for FL)
    info/ll_fallback_episode (N, 1)  the same, summed since reset
    info/dr_mass_scale, info/dr_friction, info/dr_torque_scale (N, 1)  this episode's domain
                             randomization draws (total mass / nominal, friction scale, mean
                             torque scale; 1 when cfg.randomization is off; envs/randomization.py)
    info/sim_failure (N, 1)  1 if the simulator failed in this HL step: non-finite qpos, qvel or
                             qacc, or a MuJoCo warning (bad qpos/qvel/qacc, which make MuJoCo reset
                             the data, contact or constraint buffer full); the episode then ends
                             as truncated (not terminated: it is no fall) with observation and
                             reward terms zeroed, and the collector resets the world.
                             `sim_failures` counts them over the env's life.

Invalid actions: a NaN or inf entry raises ValueError naming the key and the worlds (a policy
that emits NaN is a bug to stop on, not a fault to train through); finite out-of-bound entries are
clipped and counted in info/clipped.

v_avg uses the base positions of the last round(T / dt_HL) HL steps (13 x 30 ms = 0.39 s for
T = 0.4 s) and is divided by the exact elapsed time; before that many steps it uses all since
reset.

Reset: each world starts in double support about the nominal stand pose (base height, torso
pitch and feet spread perturbed by Gaussian noise, feet on the ground, small joint velocity
noise). The first stance leg is the rear one with respect to the commanded direction. Speed
commands are drawn uniformly from speed_range and redrawn with probability speed_resample_prob at
each HL step, unless speed_profile ((t [s], v [m/s]) pairs, piecewise constant) is given. The
slope is drawn uniformly from slope_range_deg per episode. Partial resets (`_reset` mask) reset
only the masked worlds.
"""


from envs.base import WorldsEnv
from envs.task_space_core import INFO_KEYS, REWARD_TERMS, TaskSpaceConfig, TaskSpaceCore  # noqa: F401
from tsl_rl.observation import OBS_DIM


class TaskSpaceEnv(TaskSpaceCore, WorldsEnv):
    """Batched HL task-space env (see the module docstring for the TensorDict contract): the numpy
    core (envs/task_space_core.py) under TorchRL's EnvBase."""

    def __init__(self, cfg: TaskSpaceConfig, device: str = "cpu"):
        WorldsEnv.__init__(self, cfg, OBS_DIM, cfg.action_low, cfg.action_high, cfg.gait.step_duration, device)
        self._init_task_space()
