"""The numpy core of EndToEndEnv (no torch, no TorchRL): the joint-PD baseline's config, the PD
servos, the step every joint-PD core shares (JointPDCore) and the planar worlds (EndToEndCore).
envs/end_to_end.py's EndToEndEnv holds the TensorDict contract and adds TorchRL's EnvBase.
"""

from dataclasses import dataclass, field

import mujoco
import numpy as np

from envs.config import Commands, Episode, JointPD, Pushes, Reward, Terrain, replace_checked
from envs.core import WorldsCore, validate_common
from envs.reference_gait import load_references
from envs.robots import get_robot, load_model

REWARD_TERMS = ("r_orient", "r_joint", "r_vx")
INFO_KEYS = {"v_avg": 2, "v_des": 2, "base_pos": 3, "phase": 1, "episode_step": 1, "step_count": 1,
             "saturated": 1, "clipped": 1, "non_foot_contact": 1, "sim_failure": 1}


def default_gain_robots() -> list[str]:
    """The registered robots whose constants give the end-to-end baseline's PD gains."""
    from envs.robots import ROBOTS  # noqa: PLC0415

    return sorted(n for n, r in ROBOTS.items() if getattr(r, "joint_pd_gains", ()))


@dataclass(frozen=True)
class EndToEndConfig:
    """Configuration of EndToEndEnv; build with `EndToEndConfig.for_robot(name, **overrides)`."""

    robot: str
    variant: str
    episode: Episode  # 300 policy steps of 30 ticks (33.3 Hz, 9 s); fall limits from the robot's constants
    # PD gains (for_robot: the robot's constants' joint_pd_gains), action range, reference, initial state
    joint_pd: JointPD = field(default_factory=JointPD)
    num_worlds: int = 16
    # (r_pitch, r_joint, r_vx); speed width sigma_v as TaskSpaceEnv's
    reward: Reward = field(default_factory=lambda: Reward(reward_weights=(0.3 / 0.7, 0.2 / 0.7, 0.2 / 0.7)))
    sigma_pitch: float = 0.2  # rad
    commands: Commands = field(default_factory=Commands)  # v_x in [-1, 1] m/s
    terrain: Terrain = field(default_factory=Terrain)  # flat
    pushes: Pushes = field(default_factory=Pushes)  # random training pushes: off
    init_qvel_std: float = 0.05  # rad/s per joint
    extra: dict = field(default_factory=dict)  # reserved; must stay empty

    @classmethod
    def for_robot(cls, robot: str, **overrides) -> "EndToEndConfig":
        r = get_robot(robot)
        if not getattr(r, "joint_pd_gains", ()):
            raise ValueError(f"robot {robot!r} has no end-to-end PD gains (its constants' joint_pd_gains); expected "
                             f"one of {default_gain_robots()}")
        kp, kd = r.joint_pd_gains
        base = cls(robot=robot, variant=next(iter(r.variants)), joint_pd=JointPD(kp=kp, kd=kd),
                   episode=Episode(pitch_limit=r.pitch_limit, min_base_height=r.min_base_height))
        return replace_checked(base, **overrides)

    def __post_init__(self):
        validate_common(self, REWARD_TERMS)
        if not self.sigma_pitch > 0:
            raise ValueError(f"sigma_pitch must be > 0 rad, got {self.sigma_pitch}")


def make_position_servos(m: mujoco.MjModel, kp, kd, limit, ctrl_low, ctrl_high) -> np.ndarray:
    """Turn every motor of `m` into a PD position servo run by MuJoCo at each tick: force = kp (ctrl
    - q) - kd qd, clamped to +/- limit (N m), ctrl (the target, rad) limited to [ctrl_low, ctrl_high]
    (within +/- 10 rad); implicitfast integrates the damping implicitly. Returns the limits."""
    limit = np.asarray(limit, float)
    m.actuator_gaintype[:] = mujoco.mjtGain.mjGAIN_FIXED
    m.actuator_biastype[:] = mujoco.mjtBias.mjBIAS_AFFINE
    m.actuator_gainprm[:, :] = 0.0
    m.actuator_biasprm[:, :] = 0.0
    m.actuator_gainprm[:, 0] = kp
    m.actuator_biasprm[:, 1] = -np.asarray(kp, float)
    m.actuator_biasprm[:, 2] = -np.asarray(kd, float)
    m.actuator_gear[:, 0] = 1.0
    m.actuator_ctrllimited[:] = 1
    m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1] = np.maximum(ctrl_low, -10.0), np.minimum(ctrl_high, 10.0)
    m.actuator_forcelimited[:] = 1
    m.actuator_forcerange[:, 0], m.actuator_forcerange[:, 1] = -limit, limit
    return limit


class JointPDCore(WorldsCore):
    """What the joint-PD cores share (EndToEndCore, envs.spatial_end_to_end_core.SpatialEndToEndCore):
    the action bounds about the reference, the reset and the step (PD targets, clock, commands).
    The core sets self.reference and self.phase and defines _reset_world(i), _pd_step(i, target)
    and _observe(idx)."""

    def _reset_worlds(self, idx):
        for i in idx:
            self._reset_world(i)
            self.v_ref[i] = self.v_des[i, 0]
        self._observe(idx)

    def _reference_speed(self, idx):
        """The v_x the reference is taken at: the command, or with reference_speed_rate > 0 the
        rate-limited v_ref that follows it (set to the command at a reset)."""
        return self.v_ref[idx] if self.cfg.joint_pd.reference_speed_rate > 0 else self.v_des[idx, 0]

    def _pd_action_bounds(self, model: mujoco.MjModel, cfg) -> tuple[np.ndarray, np.ndarray]:
        """Sets joint_qpos / joint_dof (motor joints' addresses) and q_low / q_high (their ranges);
        returns the action bounds: offset +/- action_half_range (offset: the reference's mean motor
        angles) within the ranges, or +/- action_half_range for residual actions."""
        nu = model.nu
        self.joint_qpos = np.array([model.jnt_qposadr[model.actuator_trnid[a, 0]] for a in range(nu)])
        self.joint_dof = np.array([model.jnt_dofadr[model.actuator_trnid[a, 0]] for a in range(nu)])
        self.q_low, self.q_high = np.full(nu, -np.inf), np.full(nu, np.inf)
        for a in range(nu):
            j = model.actuator_trnid[a, 0]
            if model.jnt_limited[j]:
                self.q_low[a], self.q_high[a] = model.jnt_range[j]
        if cfg.joint_pd.action_residual:
            return np.full(nu, -cfg.joint_pd.action_half_range), np.full(nu, cfg.joint_pd.action_half_range)
        offset = self.reference.qpos[:, self.joint_qpos].mean(axis=0)
        return (np.maximum(offset - cfg.joint_pd.action_half_range, self.q_low),
                np.minimum(offset + cfg.joint_pd.action_half_range, self.q_high))

    def _episode_info(self, idx, v_avg, base) -> None:
        """info/v_avg, v_des, base_pos, phase, episode_step of worlds idx."""
        info = self.info
        info["v_avg"][idx] = v_avg
        info["v_des"][idx] = self.v_des[idx]
        info["base_pos"][idx] = base
        info["phase"][idx, 0] = self.phase[idx]
        info["episode_step"][idx, 0] = self.episode_step[idx]

    def _step_core(self, action, n_clipped):
        rate = self.cfg.joint_pd.reference_speed_rate
        if rate > 0:  # v_ref moves toward the command in force over this step
            self.v_ref = self.v_ref + np.clip(self.v_des[:, 0] - self.v_ref, -rate * self.dt_hl, rate * self.dt_hl)
        v = self._reference_speed(slice(None))  # picks the reference over this step (ReferenceSet)
        next_phase = (self.phase + self.dt_hl / self.reference.cycle_duration(v)) % 1.0
        target = action
        if self.cfg.joint_pd.action_residual:
            ref = self.reference.at(next_phase, v)[0][:, self.joint_qpos]
            target = np.clip(ref + action, self.q_low, self.q_high)
        for i in range(self.cfg.num_worlds):
            self._run_checked(i, self._pd_step, target[i])
        self.info["clipped"][:, 0] = n_clipped
        self.phase = next_phase
        self._advance_commands()
        with np.errstate(invalid="ignore", over="ignore"):
            self._observe(np.arange(self.cfg.num_worlds))
        self._neutralize_failed()


class EndToEndCore(JointPDCore):
    """Batched joint-PD worlds as numpy arrays (EndToEndEnv's contract, envs/end_to_end.py, without
    TensorDicts): `EndToEndCore(cfg)`, then seed_np / reset_np / step_np (envs/core.py)."""

    REWARD_TERMS = REWARD_TERMS
    INFO_KEYS = INFO_KEYS

    def __init__(self, cfg: EndToEndConfig):
        model, obs_dim, low, high, window_s = self._prepare(cfg)
        self._init_core(cfg, obs_dim, low, high, window_s, model=model)
        self._init_joint_pd()

    def _prepare(self, cfg):
        """(model, observation size, action bounds, v_avg window [s]) before the worlds exist."""
        model, robot = load_model(cfg.robot, cfg.variant)
        self.reference = load_references(cfg.robot, cfg.joint_pd.reference_file, cfg.joint_pd.reference_speeds)
        nu = model.nu
        if len(cfg.joint_pd.kp) != nu:
            raise ValueError(f"{cfg.robot} has {nu} motors; kp/kd have {len(cfg.joint_pd.kp)} entries")
        low, high = self._pd_action_bounds(model, cfg)
        self.nj = nu
        return model, 5 + 2 * nu + 3, low, high, robot.step_duration

    def _init_joint_pd(self):
        self._make_servos()
        self.phase = np.zeros(self.cfg.num_worlds)
        self.v_ref = np.zeros(self.cfg.num_worlds)
        self.contact = np.zeros((self.cfg.num_worlds, 2), dtype=bool)

    def _make_servos(self):
        """Motors -> PD position servos at the physics rate, force clamped to the torque limit."""
        lo, hi = (self.q_low, self.q_high) if self.cfg.joint_pd.action_residual else (self.low, self.high)
        pd = self.cfg.joint_pd
        self._limit = make_position_servos(self.model, pd.kp, pd.kd, self.task.torque_limit, lo, hi)

    # ------------------------------------------------------------------ reset
    def _reset_world(self, i):
        cfg, rng, w = self.cfg, self._rng, self.worlds[i]
        self._new_episode(i)
        w.set_slope(self.alpha[i])
        w.set_push(np.zeros(3), 0.0, 0.0)
        d = w.d
        d.time = 0.0
        d.ctrl[:] = 0.0
        if cfg.joint_pd.init == "reference":
            self.phase[i] = rng.uniform()
            q, v = self.reference.at(self.phase[i], self.v_des[i, 0])
            d.qpos[:], d.qvel[:] = q, v
            d.qpos[0] = 0.0
            d.qpos[self.joint_qpos] += cfg.joint_pd.init_qpos_std * rng.standard_normal(self.nj)
            mujoco.mj_kinematics(self.model, d)
            gap = min(w.contact_point(leg)[2] - w.ground_height(w.contact_point(leg)[0]) for leg in (0, 1))
            d.qpos[1] -= gap  # the lower foot on the ground (any slope)
        else:
            self.phase[i] = 0.0
            r = self.robot
            d.qpos[:] = w.stand_pose(height=r.nominal_base_height, pitch=0.0, half_spread=r.stance_half_spread)
            d.qvel[:] = 0.0
        d.qvel[self.joint_dof] += cfg.init_qvel_std * rng.standard_normal(self.nj)
        d.ctrl[:] = np.clip(d.qpos[self.joint_qpos], self.model.actuator_ctrlrange[:, 0],
                            self.model.actuator_ctrlrange[:, 1])
        w.forward()
        self.contact[i] = (w.foot_in_contact(0), w.foot_in_contact(1))

    # ------------------------------------------------------------------ step
    def _pd_step(self, i, target):
        """ticks_per_step ticks with PD targets `target`: one C call unless a push is active
        (World.step applies pushes tick by tick)."""
        w = self.worlds[i]
        d, m, n = w.d, self.model, self.cfg.episode.ticks_per_step
        d.ctrl[:] = target
        t0, t1 = w.push_window
        if t1 > t0 and d.time < t1 and d.time + n * w.dt > t0:
            for _ in range(n):
                w.step(target)
        else:  # same as n World.step calls: step2, then n - 1 full steps, then step1 (invariant)
            d.xfrc_applied[w.base_body, :3] = 0.0
            mujoco.mj_step2(m, d)
            if n > 1:
                mujoco.mj_step(m, d, nstep=n - 1)
            mujoco.mj_step1(m, d)
        self.info["saturated"][i] = np.sum(np.abs(d.actuator_force) >= self._limit - 1e-9)
        self.info["non_foot_contact"][i] = float(w.non_foot_contact())
        now = (w.foot_in_contact(0), w.foot_in_contact(1))
        self.info["step_count"][i] += sum(now[k] and not self.contact[i, k] for k in (0, 1))
        self.contact[i] = now

    def _observe(self, idx):
        cfg = self.cfg
        base = np.zeros((len(idx), 3))
        low_foot = np.zeros((len(idx), 3))
        for r, i in enumerate(idx):
            w = self.worlds[i]
            base[r] = w.base_pos()
            pts = [w.contact_point(leg) for leg in (0, 1)]
            low_foot[r] = min(pts, key=lambda p: p[2] - w.ground_height(p[0]))
        qpos = np.stack([self.worlds[i].d.qpos for i in idx])
        qvel = np.stack([self.worlds[i].d.qvel for i in idx])
        pitch = np.array([self.worlds[i].torso_pitch() for i in idx])
        v_avg = self._average_velocity(idx, base)
        ph = 2 * np.pi * self.phase[idx]
        ground = np.tan(self.alpha[idx]) * base[:, 0]
        self.obs[idx] = np.concatenate([
            (base[:, 2] - ground)[:, None], pitch[:, None], qvel[:, 0:3],
            qpos[:, self.joint_qpos], qvel[:, self.joint_dof],
            np.sin(ph)[:, None], np.cos(ph)[:, None], self.v_des[idx, :1]], axis=1)
        q_ref = self.reference.at(self.phase[idx], self._reference_speed(idx))[0][:, self.joint_qpos]
        self.terms[idx, 0] = np.exp(-(pitch / cfg.sigma_pitch) ** 2)
        err2 = np.mean((qpos[:, self.joint_qpos] - q_ref) ** 2, axis=1)
        self.terms[idx, 1] = np.exp(-err2 / cfg.joint_pd.sigma_joint**2)
        self.terms[idx, 2] = np.exp(-((v_avg[:, 0] - self.v_des[idx, 0]) / cfg.reward.speed_reward_scale) ** 2)
        self._episode_info(idx, v_avg, base)
        finite = np.isfinite(qpos).all(axis=1) & np.isfinite(qvel).all(axis=1)
        height = base[:, 2] - low_foot[:, 2]
        ep = cfg.episode
        self.terminated[idx] = ~finite | (np.abs(pitch) >= ep.pitch_limit) | (height < ep.min_base_height)
