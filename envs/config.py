"""The parts every world env config is composed of, and how a config is built from flat keys.

Each env config (TaskSpaceConfig, SpatialConfig, EndToEndConfig, SpatialEndToEndConfig) holds these
parts as fields, with its own defaults, instead of repeating their fields:
- `Commands`: the speed commands (range, resampling, ramps, a fixed profile);
- `Episode`: HL steps per episode, LL ticks per HL step, the physics step, the fall limits;
- `Terrain`: the slope range, the fraction of flat episodes and the ground friction;
- `Pushes`: random pushes during training (off by default);
- `Reward`: the reward weights and the speed-reward width;
- `JointPD` (the end-to-end baselines only): PD gains, the action's range about the reference
  gait, the joint reward's width, the initial state and the reference cycles.
Each part checks its own fields once, for every env.

A config is still addressed with flat keys (`make_config("rabbit", speed_range=(0, 1),
episode_steps=100)`, `replace_checked(cfg, slope_range_deg=...)`), and it serializes flat
(`tsl_rl.train.config_to_dict` puts the fields of a class marked `PART` in place of the part: the
layout of every recipe.json written before the parts existed, so resumed runs compare equal). A
part's field names are unique across the parts and the configs that hold them.
"""

import dataclasses
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np


def _pair(name: str, value) -> None:
    if len(value) != 2 or not all(np.isfinite(value)):
        raise ValueError(f"{name} must be (low, high) with finite entries, got {value!r}")
    if value[0] > value[1]:
        raise ValueError(f"{name} must be (low, high) with low <= high, got {tuple(value)}")


@dataclass(frozen=True)
class Commands:
    """Speed commands: v_x drawn from `speed_range` at reset and redrawn with probability
    `speed_resample_prob` per HL step (a 3D config adds its own v_y range); a fraction
    `speed_ramp_prob` of the redrawn commands is reached by a linear ramp of speed_ramp_s seconds
    (drawn uniformly) instead of a step. A non-empty `speed_profile` ((t s, v_x[, v_y]) ...)
    replaces the sampling."""

    PART: ClassVar[bool] = True

    speed_range: tuple[float, float] = (-1.0, 1.0)  # m/s
    speed_resample_prob: float = 0.01  # per HL step (mean 3 s between changes)
    speed_ramp_prob: float = 0.0  # 0: every change is a step
    speed_ramp_s: tuple[float, float] = (0.5, 2.0)
    speed_profile: tuple[tuple[float, ...], ...] = ()

    def __post_init__(self):
        _pair("speed_range", self.speed_range)
        if not 0 <= self.speed_resample_prob <= 1:
            raise ValueError(f"speed_resample_prob must be in [0, 1], got {self.speed_resample_prob}")
        if not 0 <= self.speed_ramp_prob <= 1:
            raise ValueError(f"speed_ramp_prob must be in [0, 1], got {self.speed_ramp_prob}")
        lo, hi = self.speed_ramp_s
        if not 0 < lo <= hi < 60:
            raise ValueError(f"speed_ramp_s must be (low, high) seconds with 0 < low <= high < 60, got "
                             f"{self.speed_ramp_s}")


@dataclass(frozen=True)
class Episode:
    """Episode length, control rates and termination: an episode ends after `episode_steps` HL
    steps, or on a fall (|pitch| (and for Digit |roll|) >= pitch_limit, or the base lower than
    min_base_height)."""

    PART: ClassVar[bool] = True

    pitch_limit: float  # rad
    min_base_height: float  # m
    ticks_per_step: int = 30  # LL ticks (physics steps) per HL step: 33.3 Hz HL at 1 ms
    episode_steps: int = 300  # HL steps per episode (9 s)
    physics_dt: float = 0.0  # s, MuJoCo timestep (= LL tick); 0 keeps the model's 1 ms

    def __post_init__(self):
        if self.ticks_per_step < 1 or self.episode_steps < 1:
            raise ValueError(f"ticks_per_step and episode_steps must be >= 1, got "
                             f"{self.ticks_per_step}, {self.episode_steps}")
        if self.physics_dt < 0 or self.physics_dt > 0.005:
            raise ValueError(f"physics_dt must be in (0, 0.005] s (0 keeps the model's), got {self.physics_dt}")


@dataclass(frozen=True)
class Terrain:
    """The ground: one slope per episode, flat with probability slope_flat_prob, else drawn
    uniformly from slope_range_deg; and its friction."""

    PART: ClassVar[bool] = True

    slope_range_deg: tuple[float, float] = (0.0, 0.0)
    ground_friction: float = 0.0  # sliding friction of floor and feet; 0 keeps the model's
    # fraction of the episodes on flat ground (0 deg) whatever the range; 0 draws no extra number,
    # so runs without it keep their random sequence
    slope_flat_prob: float = 0.0

    def __post_init__(self):
        _pair("slope_range_deg", self.slope_range_deg)
        if not 0.0 <= self.slope_flat_prob <= 1.0:
            raise ValueError(f"slope_flat_prob must be in [0, 1], got {self.slope_flat_prob}")
        if self.ground_friction < 0:
            raise ValueError(f"ground_friction must be >= 0 (0 keeps the model's), got {self.ground_friction}")


@dataclass(frozen=True)
class Pushes:
    """Random pushes during training: at each HL step a world that no push is acting on starts one
    with probability push_prob, a horizontal force (F_x uniform in push_force_range, F_y in
    push_force_y_range) [N] on the base body (where the evaluation pushes, envs.world.set_push)
    for a duration uniform in push_duration_s [s]. push_prob 0 (the default) is off and draws no
    number, so a run without pushes keeps its random sequence."""

    PART: ClassVar[bool] = True

    push_prob: float = 0.0  # per HL step
    push_force_range: tuple[float, float] = (0.0, 0.0)  # N, world x (along the walking direction)
    push_force_y_range: tuple[float, float] = (0.0, 0.0)  # N, world y (lateral; planar robots ignore it)
    push_duration_s: tuple[float, float] = (0.1, 1.0)  # s

    def __post_init__(self):
        if not 0.0 <= self.push_prob <= 1.0:
            raise ValueError(f"push_prob must be in [0, 1], got {self.push_prob}")
        _pair("push_force_range", self.push_force_range)
        _pair("push_force_y_range", self.push_force_y_range)
        _pair("push_duration_s", self.push_duration_s)
        if not self.push_duration_s[0] > 0:
            raise ValueError(f"push_duration_s must be (low, high) seconds with 0 < low, got {self.push_duration_s}")


@dataclass(frozen=True)
class Reward:
    """Weights of the env's named reward terms (in its REWARD_TERMS order) and the width sigma_v of
    its speed terms exp(-(e_v / sigma_v)^2)."""

    PART: ClassVar[bool] = True

    reward_weights: tuple[float, ...]
    speed_reward_scale: float = 1.0  # m/s (paper: 1)

    def __post_init__(self):
        if not self.speed_reward_scale > 0:
            raise ValueError(f"speed_reward_scale must be > 0 m/s, got {self.speed_reward_scale}")


INITS = ("reference", "stand")  # JointPD.init


@dataclass(frozen=True)
class JointPD:
    """The end-to-end baselines' action (Siekmann et al. 2020 style): every motor a PD servo (kp,
    kd per motor, actuator order; () = the robot's default gains) to a target the policy sets,
    within action_half_range of the reference gait's mean angles, or about the reference at its
    phase (action_residual); the joint-tracking reward's width sigma_joint; episodes start on the
    reference ("reference", with init_qpos_std noise per joint) or standing ("stand"); the
    reference is reference_file ("" = envs/robots/<robot>/reference_gait.csv), or one cycle per
    commanded v_x in reference_speeds blended in the command (envs.reference_gait.ReferenceSet)."""

    PART: ClassVar[bool] = True

    kp: tuple[float, ...] = ()  # N m/rad
    kd: tuple[float, ...] = ()  # N m s/rad
    action_half_range: float = 1.0  # rad
    action_residual: bool = False  # targets = reference(phase) + action
    sigma_joint: float = 0.3  # rad
    init: str = "reference"
    init_qpos_std: float = 0.02  # rad per joint ("reference" init)
    reference_file: str = ""
    reference_speeds: tuple[float, ...] = ()  # m/s
    # m/s^2: the v_x the reference is taken at (cycle, phase rate) follows the command at most this
    # fast; 0 = at once. Digit's zero residual on per-speed cycles fell in 4 of 5 SWEEP worlds at the
    # 0 -> -0.5 m/s step with 0, in none with 0.5 (results/fig_sample_efficiency/digit_tune/README.md)
    reference_speed_rate: float = 0.0

    def __post_init__(self):
        if not (math.isfinite(self.reference_speed_rate) and self.reference_speed_rate >= 0):
            raise ValueError(f"reference_speed_rate must be a finite rate >= 0 m/s^2 (0: the reference follows the "
                             f"command at once), got {self.reference_speed_rate!r}")
        if len(self.kp) != len(self.kd) or not all(k > 0 for k in self.kp) or not all(k >= 0 for k in self.kd):
            raise ValueError(f"kp (> 0) and kd (>= 0) need one entry per motor, got kp={self.kp}, kd={self.kd}")
        if self.init not in INITS:
            raise ValueError(f"init must be one of {INITS}, got {self.init!r}")
        if not self.action_half_range > 0:
            raise ValueError(f"action_half_range must be > 0 rad, got {self.action_half_range}")
        if not self.sigma_joint > 0:
            raise ValueError(f"sigma_joint must be > 0 rad, got {self.sigma_joint}")
        if self.init_qpos_std < 0:
            raise ValueError(f"init_qpos_std must be >= 0 rad, got {self.init_qpos_std}")


def _parts(cfg) -> dict[str, type]:
    """{field name: part class} of the parts a config holds."""
    return {f.name: type(getattr(cfg, f.name)) for f in dataclasses.fields(cfg)
            if getattr(type(getattr(cfg, f.name)), "PART", False)}


def flat_keys(cfg) -> list[str]:
    """Every key a config takes: its own fields (not the parts) and its parts' fields."""
    parts = _parts(cfg)
    own = [f.name for f in dataclasses.fields(cfg) if f.name not in parts]
    return own + [f.name for p in parts.values() for f in dataclasses.fields(p)]


def replace_checked(base, **overrides):
    """`base` with `overrides`, given as flat keys (a part's fields, or a whole part by its field
    name) or as the config's own fields; a nested config field (Digit's `tsid`, `gait`) also takes
    a dict of some of its fields (`tsid={"compiled_qp": "eiquadprog"}`). An unknown key raises
    ValueError listing the valid ones (no silent defaults for typos)."""
    parts = _parts(base)
    owner = {f.name: name for name, p in parts.items() for f in dataclasses.fields(p)}
    own = {f.name for f in dataclasses.fields(base)}
    unknown = sorted(set(overrides) - own - set(owner))
    if unknown:
        raise ValueError(f"unknown {type(base).__name__} keys {unknown}; valid keys: {sorted(flat_keys(base))}")
    top = {k: v for k, v in overrides.items() if k in own}
    for k, v in top.items():  # a nested config given as a dict of some of its fields (JSON-friendly)
        cur = getattr(base, k)
        if isinstance(v, dict) and dataclasses.is_dataclass(cur):
            fields = {f.name for f in dataclasses.fields(cur)}
            if set(v) - fields:
                raise ValueError(f"unknown {type(cur).__name__} keys {sorted(set(v) - fields)} in {k}={v!r}; "
                                 f"valid keys: {sorted(fields)}")
            top[k] = dataclasses.replace(cur, **v)
    for name in parts:
        sub = {k: v for k, v in overrides.items() if owner.get(k) == name}
        if sub:
            top[name] = dataclasses.replace(top.get(name, getattr(base, name)), **sub)
    return dataclasses.replace(base, **top)
