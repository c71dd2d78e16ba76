"""The numpy core of the 3D task-space env (no torch, no TorchRL): N worlds of a registered 3D
robot (Digit; envs.robots.SPATIAL), each HL step 30 ticks of the 3D gait + TSID (pinocchio + piqp)
+ 1 kHz physics. envs/spatial_env.py's SpatialEnv puts TorchRL's EnvBase on top and holds the
contract (keys, mirroring, reset); a deployment loop drives the core alone
(recipes/run_exported.py --robot digit).

The robot enters through its registration only: its SpatialConstants give the config's defaults
(`SpatialConfig.for_robot(name)`), its MJCF the MuJoCo model and the pinocchio twin, and its
SpatialParts the standing pose, the TSID and the joints that turn the soles flat on a slope.
"""


from dataclasses import dataclass, field

import mujoco
import numpy as np

from envs.config import Commands, Episode, Pushes, Reward, Terrain, replace_checked
from envs.core import TaskSpaceCoreBase, validate_common
from envs.low_level import SPATIAL, low_level
from envs.randomization import RandomizationConfig
from envs.robots import SpatialConstants, get_robot, load_model, spatial_parts
from envs.world3d import SpatialWorld, make_twin, torso_rpy
from tsl_rl import alip
from tsl_rl.control import fast_tsid
from tsl_rl.control.tsid import TSIDConfig, TSIDTargets
from tsl_rl.gait import GaitConfig
from tsl_rl.gait3d import Gait3D
from tsl_rl.observation import OBS_DIM

REWARD_TERMS = TaskSpaceCoreBase.REWARD_TERMS
INFO_KEYS = {"v_avg": 2, "v_des": 2, "base_pos": 3, "com_rel": 3, "L_com": 3, "phase": 1, "step_count": 1,
             "episode_step": 1, "stance": 1, "saturated": 1, "clipped": 1, "crossing_guard": 1, "non_foot_contact": 1,
             "ll_fallback": 1, "ll_fallback_episode": 1, "sim_failure": 1,
             "dr_mass_scale": 1, "dr_friction": 1, "dr_torque_scale": 1}
FIRST_STANCES = ("left", "right", "random")  # SpatialConfig.first_stance


def spatial_robot(name: str) -> SpatialConstants:
    """The constants of registered 3D robot `name`; ValueError naming the 3D robots otherwise."""
    spatial_parts(name)  # raises for a planar or unknown robot
    return get_robot(name)


def validate_spatial(cfg) -> None:
    """Checks every 3D env config shares: a registered 3D robot, the lateral command range, the
    model's physics step."""
    robot = spatial_robot(cfg.robot)
    if len(cfg.speed_range_y) != 2 or cfg.speed_range_y[0] > cfg.speed_range_y[1]:
        raise ValueError(f"speed_range_y must be (low, high) with low <= high, got {cfg.speed_range_y}")
    if cfg.episode.physics_dt not in (0.0, robot.physics_dt):
        raise ValueError(f"{cfg.robot} runs at its model's {robot.physics_dt} s step; got physics_dt "
                         f"{cfg.episode.physics_dt}")


def robot_defaults(robot: SpatialConstants) -> dict:
    """The fields of SpatialConfig that 3D robot `robot`'s constants give (its gait, action bounds,
    step width, terminations and command ranges)."""
    return dict(robot=robot.name,
                gait=GaitConfig(step_duration=robot.step_duration, swing_clearance=robot.swing_clearance,
                                nominal_height=robot.gait_height, touchdown_min_phase=robot.touchdown_min_phase),
                action_low=robot.action_low, action_high=robot.action_high, min_step_width=robot.min_step_width,
                episode=Episode(pitch_limit=robot.pitch_limit, min_base_height=robot.min_base_height),
                commands=Commands(speed_range=robot.speed_range_x), speed_range_y=robot.speed_range_y)


def config_for_robot(cls, defaults, robot: str, overrides: dict):
    """cls(**defaults(constants of 3D robot `robot`)) with overrides (replace_checked): the
    for_robot of every 3D env config; `robot` itself is not an override."""
    if "robot" in overrides:
        raise ValueError(f"for_robot takes the robot as its first argument, got robot={overrides['robot']!r} too")
    return replace_checked(cls(**defaults(spatial_robot(robot))), **overrides)


@dataclass(frozen=True, kw_only=True)
class SpatialConfig:
    """Configuration of SpatialEnv: `SpatialConfig.for_robot(robot, **overrides)` (or
    envs.make_config(env name)) gives a registered 3D robot's defaults. The fields that the robot's
    constants give (robot_defaults) have no class default, so a config cannot take another robot's
    by mistake."""

    robot: str
    # from the robot's constants (robot_defaults; Digit's: envs/robots/digit/constants.py)
    gait: GaitConfig
    tsid: TSIDConfig = field(default_factory=lambda: TSIDConfig(w_com_xy=0.0))
    # (p_sw_x, p_sw_y rel. CoM [m], torso pitch [rad], dh [m]) in the left-stance frame (the
    # swing foot is the right one: p_sw_y < 0); from the robot's constants
    action_low: tuple[float, ...]
    action_high: tuple[float, ...]
    min_step_width: float  # m, swing landing at least this far beside the stance sole (robot's constants)
    # pitch_limit also applies to roll; the model's step only (robot's constants)
    episode: Episode
    num_worlds: int = 4
    # (r_vx, r_vy, r_Lcom, r_a): the paper's Digit weights
    reward: Reward = field(default_factory=lambda: Reward(reward_weights=(0.3, 0.3, 0.2, 0.2)))
    # v_x range (robot's constants); speed_profile ((t s, v_x, v_y m/s), ...)
    commands: Commands
    speed_range_y: tuple[float, float]  # robot's constants
    terrain: Terrain = field(default_factory=lambda: Terrain(slope_range_deg=(0.0, 10.0)))  # paper's training range
    pushes: Pushes = field(default_factory=Pushes)  # random training pushes: off
    init_qvel_std: float = 0.02
    # the stance leg every episode starts on: "left" (every run before 2026-12-23), "right", or
    # "random" (each reset draws one). Its initial action (prev_action, and the gait's command
    # until the first HL action) is the swing sole's position in the mirrored frame; "left" keeps
    # the earlier one, with y sign-flipped and so clipped to the bound, so those runs resume exactly
    first_stance: str = "left"
    # on a slope, start with the torso upright and the feet turned flat on the ground
    # (stand_upright_on_slope); False tilts the whole standing robot with the ground (tilt_about),
    # so it starts leaning H sin(alpha) downhill: every run before 2026-12-23
    upright_start: bool = False
    randomization: RandomizationConfig = field(default_factory=RandomizationConfig)  # off: nominal dynamics
    # envs/low_level.py: "compiled", the whole HL step (3D gait + TSID + ticks) in C++
    # (tsl_rl/control/fast_tsid.py, pinocchio C++ + eiquadprog, or ProxQP: tsid.compiled_qp);
    # "python", the reference Python gait + TSID (pinocchio + piqp), ~8x slower
    low_level: str = "compiled"
    extra: dict = field(default_factory=dict)

    @classmethod
    def for_robot(cls, robot: str = "digit", /, **overrides) -> "SpatialConfig":
        """The config of 3D robot `robot` (its constants' defaults, robot_defaults) with overrides."""
        return config_for_robot(cls, robot_defaults, robot, overrides)

    def __post_init__(self):
        validate_common(self, TaskSpaceCoreBase.REWARD_TERMS)
        if len(self.action_low) != 4 or len(self.action_high) != 4:
            raise ValueError(f"action_low and action_high must have 4 entries (p_sw_x, p_sw_y, pitch, dh), got "
                             f"{self.action_low} and {self.action_high}")
        validate_spatial(self)
        if self.min_step_width < 0:
            raise ValueError(f"min_step_width must be >= 0 m, got {self.min_step_width}")
        if self.first_stance not in FIRST_STANCES:
            raise ValueError(f"first_stance must be one of {FIRST_STANCES}, got {self.first_stance!r}")
        if low_level(self.low_level, SPATIAL).compiled and self.randomization.delay_ticks[1] >= fast_tsid.MAXDELAY:
            raise ValueError(f"the compiled TSID low level queues at most {fast_tsid.MAXDELAY - 1} ticks of "
                             f"actuation delay, got delay_ticks {self.randomization.delay_ticks}")


class SpatialCore(TaskSpaceCoreBase):
    """Numpy state and dynamics of N worlds of a 3D robot (envs/spatial_env.py's contract, without
    TorchRL): `SpatialCore(cfg)`, then seed_np / reset_np / step_np (envs/core.py)."""

    REWARD_TERMS = REWARD_TERMS
    INFO_KEYS = INFO_KEYS

    def __init__(self, cfg: "SpatialConfig"):
        self._init_core(cfg, OBS_DIM, cfg.action_low, cfg.action_high, 2 * cfg.gait.step_duration)
        self._init_spatial()

    def _init_spatial(self):
        cfg = self.cfg
        n = cfg.num_worlds
        w0 = self.worlds[0]
        w0.stand()
        spec = low_level(cfg.low_level, SPATIAL)
        self.controller = spec.build(self)  # the per-tick controller (envs/low_level.py)
        self._ft_gait = None
        if spec.compiled:  # the C++ loop of a whole HL step (3D gait + TSID + physics)
            self._ft_gait = fast_tsid.FastTSID.gait_params(cfg.gait, self.model, w0.base_body, w0.sole, w0.foot_geom,
                                                        w0.floor_geom)
            self._ft_state = [fast_tsid.FtGait() for _ in range(n)]
        self.gaits = [Gait3D(cfg.gait) for _ in range(n)]
        self.stance = np.zeros(n, dtype=int)
        self.prev_action = np.zeros((n, 4))
        self.stance_width = float(w0.sole_pos(0)[1] - w0.sole_pos(1)[1])
        # ALIP height H: CoM above the contact with the base at the nominal height (the standing
        # CoM offset below the base, kept)
        self.alip_height = float(w0.com()[2] - w0.d.qpos[2] + cfg.gait.nominal_height)
        self._L = np.zeros((n, 3))  # angular momentum about the stance contact (world)
        self._slope_rot = np.tile(np.eye(3), (n, 1, 1))  # each world's sole orientation on its slope
        self._init_randomization(OBS_DIM)

    def _build_worlds(self, cfg, model):
        model = model if model is not None else load_model(cfg.robot)[0]
        self.twin = make_twin(cfg.robot)
        worlds = [SpatialWorld(cfg.robot, model, self.twin) for _ in range(cfg.num_worlds)]
        return model, get_robot(cfg.robot), None, worlds

    # ------------------------------------------------------------------ reset
    def alip_parameters(self) -> dict:
        """What an ALIP planner needs to know about this env (tsl_rl.planners.alip_planner_for):
        the 3D model, the nominal robot's mass, the ALIP height H, the gait's step duration and
        width, the action bounds and the HL period."""
        cfg = self.cfg
        return {"dims": 3, "mass": self.worlds[0].mass, "height": self.alip_height,
                "step_duration": cfg.gait.step_duration, "step_width": self.stance_width,
                "action_low": cfg.action_low, "action_high": cfg.action_high, "hl_period": self.dt_hl}

    def _reset_world(self, i):
        cfg, rng, w, g = self.cfg, self._rng, self.worlds[i], self.gaits[i]
        self._new_episode(i)
        dr = self._randomize_world(i)
        if self._ft_gait is not None:  # the compiled path keeps its torque queue in the world's FtGait
            st = self._ft_state[i]
            st.delay, st.q_len, st.q_head = int(dr["delay"]), 0, 0
        w.set_slope(0.0)
        w.stand()
        if self.alpha[i] != 0.0 and cfg.upright_start:  # torso upright, feet turned flat on the ground
            stand_upright_on_slope(w, self.alpha[i])
        elif self.alpha[i] != 0.0:  # rotate the standing robot with the ground about the sole midpoint
            tilt_about(w, self.alpha[i])
        w.set_slope(self.alpha[i])
        w.set_push(np.zeros(3), 0.0, 0.0)
        om = alip.omega(self.alip_height)
        w.d.qvel[6:] = cfg.init_qvel_std * rng.standard_normal(self.model.nv - 6)
        stance = {"left": 0, "right": 1}.get(cfg.first_stance)
        if stance is None:  # "random": drawn last, so the other draws keep their order
            stance = int(rng.integers(2))
        sign = 1.0 if stance == 0 else -1.0  # the CoM moves toward the stance sole as a step begins
        w.d.qvel[1] = sign * om * (self.stance_width / 2) * np.tanh(om * cfg.gait.step_duration / 2)
        mujoco.mj_forward(w.m, w.d)
        self.stance[i] = stance
        p_rel, v_rel, z = self._swing_state(i, 1 - stance)
        a0 = np.array([p_rel[0], -p_rel[1] if cfg.first_stance == "left" else sign * p_rel[1], 0.0, 0.0])
        a0 = np.clip(a0, self.low, self.high)
        g.reset(stance, p_rel, v_rel, z, 0.0, self._height(i), self.alpha[i], self._to_world(a0, stance))
        self.prev_action[i] = a0
        self._observe(np.array([i]))

    # ------------------------------------------------------------------ helpers
    def _height(self, i):
        w = self.worlds[i]
        return float(w.base_pos()[2] - w.sole_pos(self.stance[i])[2])

    def _swing_state(self, i, leg):
        """Sole of `leg` minus CoM (x, y), its rate, and the sole's height."""
        w = self.worlds[i]
        jp, jr = np.zeros((3, w.m.nv)), np.zeros((3, w.m.nv))
        mujoco.mj_jacSite(w.m, w.d, jp, jr, w.sole[leg])
        mujoco.mj_subtreeVel(w.m, w.d)
        p = w.sole_pos(leg)
        v = jp @ w.d.qvel - w.d.subtree_linvel[w.base_body]
        return (p - w.com())[:2], v[:2], float(p[2])

    @staticmethod
    def _to_world(action, stance):
        """Mirrored (left-stance) action -> world action for `stance`."""
        a = np.array(action, float)
        if stance == 1:
            a[1] = -a[1]
        return a

    def _guard_crossing(self, i, a_world):
        """Clip the world landing y so the swing sole lands >= min_step_width beside the stance
        sole (using the current CoM); returns (action, clipped)."""
        w, st = self.worlds[i], self.stance[i]
        gap = w.sole_pos(st)[1] - w.com()[1]  # stance sole relative to the CoM
        a = a_world.copy()
        if st == 0:  # right foot swings: land right of the left sole
            a[1] = min(a[1], gap - self.cfg.min_step_width)
        else:
            a[1] = max(a[1], gap + self.cfg.min_step_width)
        return a, int(abs(a[1] - a_world[1]) > 1e-9)

    # ------------------------------------------------------------------ step
    def _begin_hl_step(self, i, action):
        """Mirror the action into the world frame, guard the step width, command the gait."""
        w, g = self.worlds[i], self.gaits[i]
        a, guard = self._guard_crossing(i, self._to_world(action, self.stance[i]))
        self.info["crossing_guard"][i] = guard
        mujoco.mj_subtreeVel(w.m, w.d)
        g.set_command(a, w.d.subtree_linvel[w.base_body][:2])
        self._slope_rot[i] = _slope_rotation(w.alpha)
        return a

    def _compiled_step(self, i) -> bool:
        # the compiled controller unwrapped and no recorder: the tick loop in C++; wrappers and
        # recorders (envs/trajectory.py, benches) need the per-tick Python loop
        return (self._ft_gait is not None and type(self.controller) is fast_tsid.FastTSID
                and self.worlds[i].on_step is None)

    def _check_touchdown(self, i):
        g = self.gaits[i]
        if g.phase >= self.cfg.gait.touchdown_min_phase and self.worlds[i].foot_force(g.swing) > 0.0:
            self._touchdown(i)

    def _tick_references(self, i) -> TSIDTargets:
        w, g = self.worlds[i], self.gaits[i]
        pc = w.sole_pos(g.stance)
        pitch, h, (pos, vel, acc) = g.advance(w.dt, w.com()[0])
        base_height, base_rate = pc[2] + h[0], h[1]
        if self.cfg.gait.height_follows_slope:  # above the ground under the base (GaitConfig)
            base_height += g.tan_alpha * (w.d.qpos[0] - pc[0])
            base_rate += g.tan_alpha * w.d.qvel[0]
        return TSIDTargets(torso_rpy=np.array([0.0, pitch[0], 0.0]), base_height=base_height,
                           base_height_rate=base_rate, swing_pos=pos, swing_vel=vel, swing_acc=acc,
                           swing_rot=self._slope_rot[i], swing_xy_from_com=True)

    def _hl_step_compiled(self, i, action):
        """The tick loop in C++ (the same sequence as _tick_loop, tsl_rl/control/_fasttsid.cpp)."""
        w, g, st = self.worlds[i], self.gaits[i], self._ft_state[i]
        fast_tsid.FastTSID.gait_to_struct(g, st)
        st.push_force[:] = [float(f) for f in w.push_force]
        st.push_t0, st.push_t1 = w.push_window
        st.swing_rot[:] = self._slope_rot[i].ravel().tolist()
        out = self.controller.hl_step(i, w.m, w.d, self._ft_gait, st, self.cfg.episode.ticks_per_step)
        fast_tsid.FastTSID.struct_to_gait(st, g)
        self.stance[i] = g.stance
        self._count_low_level(i, out.saturated, out.non_foot, out.fallbacks)

    def _touchdown(self, i):
        g = self.gaits[i]
        self.stance[i] = 1 - g.stance
        p_rel, v_rel, z = self._swing_state(i, g.stance)  # the old stance foot lifts off
        g.touchdown(p_rel, v_rel, z)

    def _observe(self, idx):
        cfg = self.cfg
        base = np.zeros((len(idx), 3))
        for k, i in enumerate(idx):
            w, st = self.worlds[i], self.stance[i]
            pc = w.sole_pos(st)
            mujoco.mj_subtreeVel(w.m, w.d)
            com = w.com()
            L_com = w.d.subtree_angmom[w.base_body].copy()
            mass = w.m.body_subtreemass[w.base_body]  # the simulated (possibly randomized) mass
            L = L_com + mass * np.cross(com - pc, w.d.subtree_linvel[w.base_body])
            base[k] = w.base_pos()
            self.info["com_rel"][i] = com - pc
            self.info["L_com"][i] = L_com
            self.info["phase"][i] = self.gaits[i].phase
            self.info["step_count"][i] = self.gaits[i].n_steps
            self.info["stance"][i] = st
            self._L[i] = L
            roll, pitch, _ = torso_rpy(w.d.qpos[3:7])
            height = base[k, 2] - pc[2]
            self.terminated[i] = (not np.all(np.isfinite(w.d.qpos))) or abs(pitch) >= cfg.episode.pitch_limit \
                or abs(roll) >= cfg.episode.pitch_limit or height < cfg.episode.min_base_height
        sign = np.where(self.stance[idx] == 1, -1.0, 1.0)
        rel, L = self.info["com_rel"][idx], self._L[idx]
        mirror = np.stack([np.ones_like(sign), sign], -1)
        self._observe_task_space(idx, rel[:, :2] * mirror, np.stack([sign * L[:, 0], L[:, 1]], -1), base,
                                 self.info["L_com"][idx], mirror)

def _slope_rotation(alpha: float) -> np.ndarray:
    """Sole orientation flat on the ground tilted by alpha about +y (uphill toward +x)."""
    c, s = np.cos(alpha), np.sin(alpha)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def stand_upright_on_slope(w: SpatialWorld, alpha: float) -> None:
    """The standing robot (SpatialWorld.stand) on the ground tilted by alpha [rad] with its torso and
    legs as on flat ground: each foot turned about its pitch joint (SpatialParts.foot_pitch_joints;
    Digit's toe pitch) by the tilt, so that its sole
    keeps its flat-ground orientation relative to the ground, then the robot lowered or raised until
    the soles' centres touch the ground (z = tan(alpha) x). The CoM then sits above the soles as on
    flat ground, where tilt_about's pose puts it about H sin(alpha) downhill of them."""
    m, d = w.m, w.d

    def sole_pitch(side):  # rotation of the sole's normal about +y, toward +x positive
        R = d.site_xmat[w.sole[side]].reshape(3, 3)
        return float(np.arctan2(R[0, 2], R[2, 2]))

    mujoco.mj_kinematics(m, d)
    for side, name in enumerate(w.parts.foot_pitch_joints):
        adr = m.jnt_qposadr[m.joint(name).id]
        target = sole_pitch(side) - alpha  # the ground's normal leans back by alpha, uphill toward +x
        q0, f0 = d.qpos[adr], sole_pitch(side) - target
        d.qpos[adr] = q0 + 1e-3
        mujoco.mj_kinematics(m, d)
        slope = (sole_pitch(side) - target - f0) / 1e-3  # d(sole pitch)/d(joint): +-1 (the side's axis sign)
        q = q0
        for _ in range(3):  # Newton on the one joint; the map is a rotation about a fixed axis
            d.qpos[adr] = q
            mujoco.mj_kinematics(m, d)
            q -= (sole_pitch(side) - target) / slope
        d.qpos[adr] = q
        mujoco.mj_kinematics(m, d)
        if abs(sole_pitch(side) - target) > 1e-6:
            raise RuntimeError(f"{name}: could not turn the foot flat on a {np.degrees(alpha):.1f} deg slope")
    gap = [d.site_xpos[s][2] - np.tan(alpha) * d.site_xpos[s][0] for s in w.sole]
    d.qpos[2] -= min(gap)
    mujoco.mj_forward(m, d)


def tilt_about(w: SpatialWorld, alpha: float) -> None:
    """Rotate the standing robot by the ground's tilt about the midpoint of its soles."""
    q = np.zeros(4)
    mujoco.mju_axisAngle2Quat(q, np.array([0.0, 1.0, 0.0]), -alpha)
    mid = 0.5 * (w.sole_pos(0) + w.sole_pos(1))
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, q)
    w.d.qpos[:3] = mid + R.reshape(3, 3) @ (w.d.qpos[:3] - mid)
    out = np.zeros(4)
    mujoco.mju_mulQuat(out, q, w.d.qpos[3:7].copy())
    w.d.qpos[3:7] = out
    mujoco.mj_forward(w.m, w.d)
