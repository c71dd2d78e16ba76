"""The numpy core of SpatialEndToEndEnv (no torch, no TorchRL): the joint-PD baseline of a
registered 3D robot (Digit; envs.robots.SPATIAL): config, gains and worlds.
envs/spatial_end_to_end.py's SpatialEndToEndEnv holds the TensorDict contract and adds TorchRL's
EnvBase. The robot enters through its registration: its SpatialConstants give the config's
defaults, its MJCF the model (its joint equalities, Digit's tarsus = -knee, are restored after
the start's joint noise), its standing pose the "stand" start, and its recorded
reference gait (envs/robots/<name>/reference_gait.csv, or reference_file) the rest.
"""

from dataclasses import dataclass, field

import mujoco
import numpy as np

from envs.config import Commands, Episode, JointPD, Pushes, Reward, Terrain
from envs.core import validate_common
from envs.end_to_end_core import JointPDCore, make_position_servos
from envs.reference_gait import load_references
from envs.robots import get_robot, load_model
from envs.spatial_core import config_for_robot, spatial_robot, tilt_about, torso_rpy, validate_spatial
from envs.world3d import SpatialWorld

REWARD_TERMS = ("r_orient", "r_joint", "r_vx", "r_vy")
INFO_KEYS = {"v_avg": 2, "v_des": 2, "base_pos": 3, "phase": 1, "episode_step": 1, "step_count": 1,
             "saturated": 1, "clipped": 1, "non_foot_contact": 1, "sim_failure": 1}


def obs_dim(nu: int) -> int:
    """Observation size of a robot with nu motors: base height, quaternion, base linear and angular
    velocity, motor angles and rates, clock (sin, cos), command (v_x, v_y)."""
    return 1 + 4 + 3 + 3 + 2 * nu + 2 + 2


# PD gains per motor: kp = torque limit / GAIN_ERROR_RAD (a target GAIN_ERROR_RAD away saturates the
# motor), kd = kp / 10. Siekmann's Cassie gains (hip 100, knee 96, foot 50 N m/rad) let Digit's
# knees sag ~0.6 rad while standing (the TSID's standing knee torque is 59 N m per leg, twice that
# in single support; the reduced model has no leg springs), and the stand collapsed in 0.7 s.
GAIN_ERROR_RAD = 0.25


def default_gains(model: mujoco.MjModel) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(kp [N m/rad], kd [N m s/rad]) in actuator order."""
    kp = model.actuator_ctrlrange[:, 1] / GAIN_ERROR_RAD
    return tuple(float(k) for k in kp), tuple(float(k) / 10.0 for k in kp)


def robot_defaults(robot) -> dict:
    """The fields of SpatialEndToEndConfig that 3D robot `robot`'s constants give (terminations,
    command ranges)."""
    return dict(robot=robot.name, episode=Episode(pitch_limit=robot.pitch_limit, min_base_height=robot.min_base_height),
                commands=Commands(speed_range=robot.speed_range_x), speed_range_y=robot.speed_range_y)


@dataclass(frozen=True, kw_only=True)
class SpatialEndToEndConfig:
    """Configuration of SpatialEndToEndEnv: `SpatialEndToEndConfig.for_robot(robot, **overrides)`
    (or envs.make_config(env name)) gives a registered 3D robot's defaults; the robot-given fields
    (robot_defaults) have no class default."""

    robot: str
    # pitch_limit also applies to roll (robot's constants)
    episode: Episode
    # PD gains (() = default_gains), action range, reference (envs/robots/<robot>/), initial state
    joint_pd: JointPD = field(default_factory=JointPD)
    num_worlds: int = 8
    # (r_orient, r_joint, r_vx, r_vy)
    reward: Reward = field(default_factory=lambda: Reward(reward_weights=(0.3 / 0.9, 0.2 / 0.9, 0.2 / 0.9, 0.2 / 0.9)))
    sigma_orient: float = 0.2  # rad
    # v_x range (robot's constants); speed_profile ((t s, v_x, v_y m/s), ...)
    commands: Commands
    speed_range_y: tuple[float, float]  # robot's constants
    terrain: Terrain = field(default_factory=lambda: Terrain(slope_range_deg=(0.0, 10.0)))  # the paper's training range
    pushes: Pushes = field(default_factory=Pushes)  # random training pushes: off
    init_qvel_std: float = 0.05  # rad/s per motor
    extra: dict = field(default_factory=dict)

    @classmethod
    def for_robot(cls, robot: str = "digit", /, **overrides) -> "SpatialEndToEndConfig":
        """The config of 3D robot `robot` (its constants' defaults, robot_defaults) with overrides."""
        return config_for_robot(cls, robot_defaults, robot, overrides)

    def __post_init__(self):
        validate_common(self, REWARD_TERMS)
        if not self.sigma_orient > 0:
            raise ValueError(f"sigma_orient must be > 0 rad, got {self.sigma_orient}")
        validate_spatial(self)


class SpatialEndToEndCore(JointPDCore):
    """Batched joint-PD worlds of a 3D robot as numpy arrays (SpatialEndToEndEnv's contract,
    envs/spatial_end_to_end.py, without TensorDicts): `SpatialEndToEndCore(cfg)`, then seed_np /
    reset_np / step_np (envs/core.py)."""

    REWARD_TERMS = REWARD_TERMS
    INFO_KEYS = INFO_KEYS

    def __init__(self, cfg: SpatialEndToEndConfig):
        model, low, high, window_s = self._prepare(cfg)
        self._init_core(cfg, obs_dim(model.nu), low, high, window_s, model=model)
        self._init_joint_pd()

    def _prepare(self, cfg):
        """(model with PD servos, action bounds, v_avg window [s]) before the worlds exist."""
        model = load_model(cfg.robot)[0]
        self.reference = load_references(cfg.robot, cfg.joint_pd.reference_file, cfg.joint_pd.reference_speeds)
        nu = model.nu
        kp, kd = (cfg.joint_pd.kp, cfg.joint_pd.kd) if cfg.joint_pd.kp else default_gains(model)
        if len(kp) != nu:
            raise ValueError(f"{cfg.robot} has {nu} motors; kp/kd have {len(kp)} entries")
        if self.reference.qpos.shape[1] != model.nq:
            raise ValueError(f"reference gait has {self.reference.qpos.shape[1]} qpos entries, the model {model.nq}; "
                             f"regenerate it with `python recipes/make_reference_gait.py --robot {cfg.robot}`")
        low, high = self._pd_action_bounds(model, cfg)
        limit = model.actuator_ctrlrange[:, 1].copy()  # the motor torque limits of the TSID model
        lo, hi = (self.q_low, self.q_high) if cfg.joint_pd.action_residual else (low, high)
        self._limit = make_position_servos(model, kp, kd, limit, lo, hi)
        self.nj = nu
        # the model's joint couplings (Digit: tarsus = -knee); restored after the noise
        self._coupled = joint_couplings(model)
        # v_avg over the task-space env's window (a stride), so both methods are judged by the same speed
        return model, low, high, 2 * spatial_robot(cfg.robot).step_duration

    def _init_joint_pd(self):
        self.phase = np.zeros(self.cfg.num_worlds)
        self.v_ref = np.zeros(self.cfg.num_worlds)
        self.contact = np.zeros((self.cfg.num_worlds, 2), dtype=bool)

    def _build_worlds(self, cfg, model):
        model = model if model is not None else load_model(cfg.robot)[0]
        worlds = [SpatialWorld(cfg.robot, model, twin=_NO_TWIN) for _ in range(cfg.num_worlds)]
        return model, get_robot(cfg.robot), None, worlds

    # ------------------------------------------------------------------ reset
    def _reset_world(self, i):
        cfg, rng, w = self.cfg, self._rng, self.worlds[i]
        self._new_episode(i)
        w.set_push(np.zeros(3), 0.0, 0.0)
        if cfg.joint_pd.init == "reference":
            w.set_slope(self.alpha[i])
            mujoco.mj_resetData(w.m, w.d)
            w.set_slope(self.alpha[i])
            self.phase[i] = rng.uniform()
            q, v = self.reference.at(self.phase[i], self.v_des[i, 0])
            d = w.d
            d.qpos[:], d.qvel[:] = q, v
            d.qpos[0] = 0.0
            d.qpos[3:7] /= np.linalg.norm(d.qpos[3:7])
            d.qpos[self.joint_qpos] += cfg.joint_pd.init_qpos_std * rng.standard_normal(self.nj)
            for joint, source, c0, c1, q0, q0_source in self._coupled:
                d.qpos[joint] = q0 + c0 + c1 * (d.qpos[source] - q0_source)
            mujoco.mj_kinematics(w.m, d)
            gap = min(w.d.site_xpos[s][2] - w.ground_height(w.d.site_xpos[s][0]) for s in w.sole)
            d.qpos[2] -= gap
        else:
            self.phase[i] = 0.0
            w.set_slope(0.0)
            w.stand()
            if self.alpha[i] != 0.0:
                tilt_about(w, self.alpha[i])
            w.set_slope(self.alpha[i])
        d = w.d
        d.qvel[self.joint_dof] += cfg.init_qvel_std * rng.standard_normal(self.nj)
        d.ctrl[:] = np.clip(d.qpos[self.joint_qpos], self.model.actuator_ctrlrange[:, 0],
                            self.model.actuator_ctrlrange[:, 1])
        mujoco.mj_forward(w.m, d)
        self.contact[i] = (w.foot_force(0) > 0.0, w.foot_force(1) > 0.0)

    # ------------------------------------------------------------------ step
    def _pd_step(self, i, target):
        """ticks_per_step ticks with PD targets `target`: one C call unless a push is active."""
        w = self.worlds[i]
        d, m, n = w.d, self.model, self.cfg.episode.ticks_per_step
        t0, t1 = w.push_window
        if t1 > t0 and d.time < t1 and d.time + n * w.dt > t0:
            for _ in range(n):
                w.step(target)  # applies the push tick by tick
        else:
            d.ctrl[:] = target
            d.xfrc_applied[w.base_body, :3] = 0.0
            mujoco.mj_step(m, d, nstep=n)
        self.info["saturated"][i] = np.sum(np.abs(d.actuator_force) >= self._limit - 1e-9)
        self.info["non_foot_contact"][i] = float(w.non_foot_contact())
        now = (w.foot_force(0) > 0.0, w.foot_force(1) > 0.0)
        self.info["step_count"][i] += sum(now[k] and not self.contact[i, k] for k in (0, 1))
        self.contact[i] = now

    def _observe(self, idx):
        cfg = self.cfg
        n = len(idx)
        base, rpy, low_sole = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n)
        qpos = np.stack([self.worlds[i].d.qpos for i in idx])
        qvel = np.stack([self.worlds[i].d.qvel for i in idx])
        for r, i in enumerate(idx):
            w = self.worlds[i]
            base[r] = w.base_pos()
            rpy[r] = torso_rpy(w.d.qpos[3:7])
            low_sole[r] = min(w.d.site_xpos[s][2] for s in w.sole)
        v_avg = self._average_velocity(idx, base)
        ph = 2 * np.pi * self.phase[idx]
        ground = np.tan(self.alpha[idx]) * base[:, 0]
        self.obs[idx] = np.concatenate([
            (base[:, 2] - ground)[:, None], qpos[:, 3:7], qvel[:, 0:3], qvel[:, 3:6],
            qpos[:, self.joint_qpos], qvel[:, self.joint_dof],
            np.sin(ph)[:, None], np.cos(ph)[:, None], self.v_des[idx]], axis=1)
        q_ref = self.reference.at(self.phase[idx], self._reference_speed(idx))[0][:, self.joint_qpos]
        err = (v_avg - self.v_des[idx]) / cfg.reward.speed_reward_scale
        self.terms[idx, 0] = np.exp(-np.sum(rpy**2, axis=1) / cfg.sigma_orient**2)
        err2 = np.mean((qpos[:, self.joint_qpos] - q_ref) ** 2, axis=1)
        self.terms[idx, 1] = np.exp(-err2 / cfg.joint_pd.sigma_joint**2)
        self.terms[idx, 2] = np.exp(-err[:, 0] ** 2)
        self.terms[idx, 3] = np.exp(-err[:, 1] ** 2)
        self._episode_info(idx, v_avg, base)
        finite = np.isfinite(qpos).all(axis=1) & np.isfinite(qvel).all(axis=1)
        tilt = np.maximum(np.abs(rpy[:, 0]), np.abs(rpy[:, 1]))
        ep = cfg.episode
        self.terminated[idx] = ~finite | (tilt >= ep.pitch_limit) | (base[:, 2] - low_sole < ep.min_base_height)


def joint_couplings(model: mujoco.MjModel) -> list[tuple[int, int, float, float, float, float]]:
    """(qpos address of joint a, of joint b, c0, c1, qpos0 of a, qpos0 of b) of each active joint
    equality, MuJoCo's q_a - q0_a = c0 + c1 (q_b - q0_b) with q0 the joints' reference positions
    (linear polycoef only, as pinocchio's twin reads), in the model's order."""
    out = []
    for e in range(model.neq):
        if model.eq_type[e] != mujoco.mjtEq.mjEQ_JOINT or not model.eq_active0[e]:
            continue
        a, b = model.eq_obj1id[e], model.eq_obj2id[e]
        coef = model.eq_data[e, :5]
        if b < 0:
            raise ValueError(f"joint equality {e} fixes one joint ({model.joint(a).name}, no joint2); expected a "
                             f"two-joint coupling")
        if np.any(coef[2:] != 0.0):
            raise ValueError(f"joint equality {e} ({model.joint(a).name}): only a linear coupling q_a = c0 + c1 q_b "
                             f"is supported, got polycoef {coef.tolist()}")
        qa, qb = int(model.jnt_qposadr[a]), int(model.jnt_qposadr[b])
        out.append((qa, qb, float(coef[0]), float(coef[1]), float(model.qpos0[qa]), float(model.qpos0[qb])))
    return out


class _NoTwin:
    """Stands in for SpatialWorld's pinocchio twin: the joint-PD env never asks for the TSID state."""

    def state_from_mujoco(self, qpos, qvel):
        raise RuntimeError("SpatialEndToEndEnv has no pinocchio twin")


_NO_TWIN = _NoTwin()
