"""Named constants of one robot (data only). Each robot folder instantiates one: a planar robot a
RobotConstants, a 3D robot (Digit) a SpatialConstants; both are a RobotDescription. A 3D robot also
gives the code the 3D core needs beside its constants (SpatialParts: its standing pose and TSID)."""

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable


@runtime_checkable
class RobotDescription(Protocol):
    """What every registered robot's constants give (envs.robots.ROBOTS), planar or 3D: the names
    the worlds, gaits and terminations read, in the units below. load_model(name, variant)
    compiles it; tests/test_world.py checks each against its compiled model."""

    name: str
    model_file: str  # MJCF in envs/robots/<name>/ (or the builder's source)
    total_mass: float  # kg
    base_site: str  # site at the base: heights and swing positions are relative to it
    torso_body: str  # body whose pitch is the torso-pitch output
    foot_bodies: tuple[str, str]  # (left, right)
    foot_sites: tuple[str, str]  # contact points (point feet) or sole centres
    foot_geoms: tuple[str, str]  # geoms whose ground contact is a touchdown
    nominal_base_height: float  # m
    step_duration: float  # s, T
    swing_clearance: float  # m at T/2
    action_low: tuple[float, float, float, float]  # HL action bounds (p_sw_x, p_sw_y, pitch, dh)
    action_high: tuple[float, float, float, float]
    pitch_limit: float  # rad: |torso pitch| >= this terminates
    min_base_height: float  # m: base height below this terminates
    variants: dict  # geometry variant -> {geom name: radius m}; the first is the default
    max_slope_deg: float  # |slope| its envs accept: where it resets and steps (envs.core.validate_common)


@dataclass(frozen=True)
class RobotConstants:
    """Names, units and chosen gait parameters of a planar robot model."""

    name: str
    model_file: str  # file in the robot folder, or "gymnasium:<file>" for gymnasium's assets
    total_mass: float  # kg (checked against the compiled model in tests)
    base_site: str  # site at the "base" (hip); heights and swing positions are relative to it
    torso_body: str  # body whose pitch is the torso pitch output
    foot_bodies: tuple[str, str]  # (left, right)
    foot_sites: tuple[str, str]  # point-foot centres or sole midpoints
    foot_geoms: tuple[str, str]  # geoms whose ground contact counts as a touchdown
    flat_feet: bool  # True: foot pitch outputs (swing and stance) are tracked
    actuators: tuple[str, ...]
    torque_limit: float  # N m, symmetric, every actuator
    nominal_base_height: float  # m, H_nom: base above the stance contact point
    step_duration: float  # s, T
    swing_clearance: float  # m above the start-end line at T/2
    stance_half_spread: float  # m, initial feet offset about the base
    action_low: tuple[float, float, float, float]  # (p_sw_x m, p_sw_y m, pitch rad, dh m)
    action_high: tuple[float, float, float, float]
    fl_kp: tuple[float, ...]  # 1/s^2, one per task-space output
    fl_kd: tuple[float, ...]  # 1/s
    pitch_limit: float  # rad, terminate when |torso pitch| >= this
    min_base_height: float  # m, terminate when base height above the stance contact < this
    variants: dict = field(default_factory=dict)  # geometry variant -> {geom name: radius m}
    shank_length: float = 0.0  # m, knee to point-foot contact (point feet only)
    # joint angles [rad] seeding the stand-pose IK on the knees-forward (human-like) branch
    ik_seed: dict = field(default_factory=dict)
    # deg, |slope| its envs accept (envs.core.validate_common): measure it as the built-in robots'
    # (envs/robots/rabbit/constants.py); the default is unmeasured
    max_slope_deg: float = 45.0
    # ((kp per motor N m/rad), (kd per motor N m s/rad)) of the end-to-end joint-PD baseline
    # (envs.register_end_to_end_env); () = the robot has none
    joint_pd_gains: tuple = ()


@dataclass(frozen=True)
class SpatialConstants:
    """Names, units and task-space gait parameters of a 3D robot with flat feet (the defaults of
    its envs/spatial_core.py SpatialConfig; Digit's: envs/robots/digit/constants.py)."""

    name: str
    model_file: str  # MJCF in the robot folder (or an absolute path): MuJoCo and the pinocchio twin read it
    total_mass: float  # kg (checked against the compiled model in tests)
    nominal_base_height: float  # m, base above flat ground in the standing pose
    physics_dt: float  # s, the model's timestep (the only one its envs run at)
    torso_body: str  # the floating root body, whose roll and pitch terminate
    base_site: str  # site at the base (the IMU): base height and pushes
    foot_bodies: tuple[str, str]  # (left, right)
    foot_sites: tuple[str, str]  # sole centres, x forward, z the sole normal
    foot_geoms: tuple[str, str]  # geoms whose ground contact is a touchdown
    pitch_limit: float  # rad: |torso pitch| or |roll| >= this terminates
    min_base_height: float  # m: base height above the stance sole below this terminates
    speed_range_x: tuple[float, float]  # m/s, commanded v_x
    speed_range_y: tuple[float, float]  # m/s, commanded v_y
    step_duration: float  # s, T
    swing_clearance: float  # m above the start-end line at T/2
    gait_height: float  # m, the gait's base height above the stance sole
    touchdown_min_phase: float  # a swing-foot contact before this phase is not a touchdown
    # HL action (p_sw_x, p_sw_y rel. CoM [m], torso pitch [rad], dh [m]) in the left-stance frame
    # (the swing foot is the right one: p_sw_y < 0)
    action_low: tuple[float, float, float, float]
    action_high: tuple[float, float, float, float]
    min_step_width: float  # m, swing landing at least this far beside the stance sole
    # one geometry, as its MJCF file has it (the pinocchio twin reads the file: a resized variant
    # would differ from it)
    variants: dict = field(default_factory=lambda: {"nominal": {}})
    max_slope_deg: float = 45.0  # |slope| its envs accept; measure it (the default is unmeasured)

    def __post_init__(self):
        for name in ("action_low", "action_high", "speed_range_x", "speed_range_y"):
            value = getattr(self, name)
            if not isinstance(value, tuple) or not all(isinstance(v, (int, float)) for v in value):
                raise ValueError(f"{self.name}: {name} must be a tuple of numbers, got {value!r}")
        for name in ("physics_dt", "step_duration", "gait_height", "total_mass", "nominal_base_height"):
            if not isinstance(getattr(self, name), (int, float)):
                raise ValueError(f"{self.name}: {name} must be a number, got {getattr(self, name)!r}")
        for name in ("speed_range_x", "speed_range_y"):
            if len(getattr(self, name)) != 2:
                raise ValueError(f"{self.name}: {name} must be (low, high), got {getattr(self, name)!r}")
        for name in ("action_low", "action_high"):
            if len(getattr(self, name)) != 4:
                raise ValueError(f"{self.name}: {name} needs 4 entries (p_sw_x, p_sw_y, pitch, dh), got "
                                 f"{getattr(self, name)!r}")
        if any(lo > hi for lo, hi in zip(self.action_low, self.action_high, strict=True)):
            raise ValueError(f"{self.name}: action_low {self.action_low} must be <= action_high {self.action_high}")
        for name in ("speed_range_x", "speed_range_y"):
            lo, hi = getattr(self, name)
            if lo > hi:
                raise ValueError(f"{self.name}: {name} must be (low, high) with low <= high, got {(lo, hi)}")
        for name in ("physics_dt", "step_duration", "gait_height", "total_mass", "nominal_base_height"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{self.name}: {name} must be > 0, got {getattr(self, name)!r}")
        if list(self.variants) != ["nominal"] or self.variants["nominal"]:
            raise ValueError(f"{self.name}: a 3D robot has one geometry, its MJCF file's (variants "
                             f"{{'nominal': {{}}}}; the pinocchio twin reads the file), got {self.variants!r}")


@dataclass(frozen=True)
class SpatialParts:
    """The code a 3D robot gives envs/spatial_core.py beside its SpatialConstants (registered with
    envs.robots.register_robot(..., spatial=...)). Each callable is called with the robot's
    compiled MjModel; the mirror convention is the core's (left and right swap with y -> -y)."""

    # (model) -> qpos (nq,): the standing pose on flat ground, base upright at the nominal height
    nominal_qpos: Callable
    # (model, twin, TSIDConfig, posture q) -> tsl_rl.control.tsid.TaskSpaceID: the robot's TSID
    # (actuators in ctrl order, limits, joints held at the posture, sole size)
    make_tsid: Callable
    # (left, right) joints that turn each sole about its y axis: the stand flat on a slope
    foot_pitch_joints: tuple[str, str]

    def __post_init__(self):
        for name in ("nominal_qpos", "make_tsid"):
            if not callable(getattr(self, name)):
                raise ValueError(f"SpatialParts.{name} must be a callable, got {getattr(self, name)!r}")
        joints = self.foot_pitch_joints
        if not (isinstance(joints, tuple) and len(joints) == 2 and all(isinstance(j, str) and j for j in joints)):
            raise ValueError(f"SpatialParts.foot_pitch_joints must be (left joint name, right joint name), "
                             f"got {joints!r}")
