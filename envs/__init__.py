"""Simulated worlds and their TorchRL EnvBase wrappers.

REGISTRY maps an env name to ("module:EnvClass", default config factory); `make_env(name,
**overrides)` builds it. Importing `envs` imports neither torch nor TorchRL (the env classes load
on first use), so a deployment loop can use the numpy cores (envs/task_space_core.py).
"""

import copy
import importlib
from collections.abc import Callable
from dataclasses import dataclass, field

from envs.low_level import LOW_LEVELS, low_levels, per_tick_low_level, register_low_level  # noqa: F401
from envs.task_space_core import TaskSpaceConfig


def _e2e_config(robot, **kw):
    from envs.end_to_end_core import EndToEndConfig  # noqa: PLC0415

    return EndToEndConfig.for_robot(robot, **kw)


def _spatial_config(robot, **kw):
    from envs.spatial_core import SpatialConfig  # noqa: PLC0415  (imports pinocchio)

    return SpatialConfig.for_robot(robot, **kw)


def _spatial_e2e_config(robot, **kw):
    from envs.spatial_end_to_end_core import SpatialEndToEndConfig  # noqa: PLC0415  (imports pinocchio)

    return SpatialEndToEndConfig.for_robot(robot, **kw)


# a planar robot's reference recording (RobotTraits.reference_recording): the Python FL, and a
# start without the stand pose's height, pitch and spread noise
PLANAR_RECORDING = {"low_level": "reference", "init_height_std": 0.0, "init_pitch_std": 0.0, "init_spread_std": 0.0}


@dataclass(frozen=True)
class RobotTraits:
    """What the recipes need to know about a robot, so that they read it here instead of
    branching on robot names."""

    lateral: bool  # 3D: commands, tracking and grids have a v_y part (planar robots: v_y = 0 only)
    hidden: int  # LSTM units per layer of its HL policy (the paper: 128 planar, 256 Digit)
    low_level: str  # the task-space low level's name in figures and tables
    train_slopes_deg: tuple[float, float]  # the paper's training slopes (Digit 0..10; the planar figures' flat runs)
    reference_gait_speed: float  # m/s, the end-to-end baseline's recorded reference gait
    physics_dt: float = 0.0  # s, the compiled model's timestep (0: read from the model when needed)
    # env overrides under which recipes/make_reference_gait.py records the reference (besides the
    # command, flat ground and no initial joint-velocity noise): a per-tick (not compiled) low
    # level, and no initial-state noise of the robot's own (default: PLANAR_RECORDING's; the
    # recorder reads a deep copy)
    reference_recording: dict = field(default_factory=lambda: copy.deepcopy(PLANAR_RECORDING))


# env name -> ("module:EnvClass", default config factory); the env's robot; each robot's traits.
# Filled by register_env (the built-in envs below, one call each)
REGISTRY: dict[str, tuple[str, Callable]] = {}
ENV_ROBOT: dict[str, str] = {}
ROBOT_TRAITS: dict[str, RobotTraits] = {}


def register_env(name: str, robot: str, env_class: str, make_config: Callable, traits: RobotTraits | None = None,
                 *, replace: bool = False) -> None:
    """Register env `name` of robot `robot` (registered first with envs.robots.register_robot):
    its EnvBase class ("module:Class") and default config factory (**overrides -> config). The
    first env of a robot gives the robot's traits. A name already taken is refused unless
    replace. A registration lives in this process (worker processes see the built-in ones)."""
    _check_robot(robot)
    module, _, cls = env_class.partition(":")
    if not module or not cls:
        raise ValueError(f"env_class must be 'module:Class' (e.g. 'envs.task_space:TaskSpaceEnv'), got {env_class!r}")
    if not callable(make_config):
        raise ValueError(f"make_config must be a callable (**overrides -> config), got {make_config!r}")
    if traits is not None and not isinstance(traits, RobotTraits):
        raise ValueError(f"traits must be an envs.RobotTraits, got {type(traits).__name__}")
    if name in REGISTRY and not replace:
        raise ValueError(f"env {name!r} is already registered; pass replace=True to redefine it")
    if traits is None and robot not in ROBOT_TRAITS:
        raise ValueError(f"env {name!r} is robot {robot!r}'s first: pass its RobotTraits (or register its task-space "
                         f"env first, register_task_space_env / register_spatial_env, which take them)")
    REGISTRY[name] = (env_class, make_config)
    ENV_ROBOT[name] = robot
    if traits is not None:
        ROBOT_TRAITS[robot] = traits


def _check_robot(robot: str) -> None:
    from envs.robots import ROBOTS  # noqa: PLC0415

    if robot not in ROBOTS:
        raise ValueError(f"robot {robot!r} is not registered (envs.robots.register_robot); known: {sorted(ROBOTS)}")


def _config_factory(name: str, robot: str, build: Callable, defaults: dict, check: bool = True) -> Callable:
    """The config factory of env `name` of robot `robot`: build(**defaults, **overrides), checked
    now unless not `check` (a bad default is an error at registration) and refusing an override of
    a fixed default (e.g. rabbit_real's variant) by name."""
    _check_robot(robot)
    if "max_slope_deg" in defaults:
        raise ValueError(f"env {name!r}: max_slope_deg is the robot's constant (RobotConstants.max_slope_deg), "
                         f"not an env default")
    if check:
        build(**defaults)  # raises naming an unknown key, a bad value or a robot the env cannot take

    def make(**kw):
        if "robot" in kw:
            raise ValueError(f"env {name!r} is robot {robot!r}'s; got robot={kw['robot']!r} (register an env of that "
                             f"robot instead)")
        fixed = sorted(set(kw) & set(defaults))
        if fixed:
            raise ValueError(f"env {name!r} fixes {fixed} ({ {k: defaults[k] for k in fixed} }); register another "
                             f"env to change them")
        return build(**defaults, **kw)

    return make


def register_task_space_env(name: str, robot: str, traits: RobotTraits | None = None, *, replace: bool = False,
                            **defaults) -> None:
    """Register the planar task-space env `name` of robot `robot` (TaskSpaceEnv) with fixed config
    defaults (e.g. variant="real"). What adding a planar robot takes: its folder (constants, with
    the measured slope limit, and model; envs/robots/__init__.py registers it) and this call
    (tests/test_env_contract.py builds a toy kneed walker that way)."""
    register_env(name, robot, "envs.task_space:TaskSpaceEnv",
                 _config_factory(name, robot, lambda **kw: TaskSpaceConfig.for_robot(robot, **kw), defaults), traits,
                 replace=replace)


def register_spatial_env(name: str, robot: str, traits: RobotTraits | None = None, *, replace: bool = False,
                         **defaults) -> None:
    """Register the 3D task-space env `name` of 3D robot `robot` (SpatialEnv, TSID low level) with
    fixed config defaults. What adding a 3D robot takes: its folder (SpatialConstants, MJCF and
    SpatialParts; envs.robots.register_robot(..., spatial=...)) and this call (tests/test_spatial_robot.py
    builds a toy 3D biped that way)."""
    from envs.robots import spatial_parts  # noqa: PLC0415

    spatial_parts(robot)  # raises for a planar or unknown robot
    # defaults are checked now; without any, the config is built at first use (the 3D config
    # imports pinocchio, which `import envs` does not)
    make = _config_factory(name, robot, lambda **kw: _spatial_config(robot, **kw), defaults, check=bool(defaults))
    register_env(name, robot, "envs.spatial_env:SpatialEnv", make, traits, replace=replace)


def register_end_to_end_env(name: str, robot: str, *, replace: bool = False, **defaults) -> None:
    """Register the end-to-end joint-PD baseline `name` of robot `robot` (Siekmann et al. 2020
    style). A planar robot gets EndToEndEnv, whose constants give its PD gains (joint_pd_gains; a
    robot without them is refused by EndToEndConfig.for_robot); a 3D robot (registered with
    SpatialParts) gets SpatialEndToEndEnv, with gains from its motors' torque limits
    (envs.spatial_end_to_end_core.default_gains). Both read the robot's recorded reference gait
    (`python recipes/make_reference_gait.py --robot <name>`, or the reference_file default)."""
    from envs.robots import SPATIAL  # noqa: PLC0415

    _check_robot(robot)
    if robot in SPATIAL:  # checked at first use when it has no defaults (the 3D config imports pinocchio)
        make = _config_factory(name, robot, lambda **kw: _spatial_e2e_config(robot, **kw), defaults,
                               check=bool(defaults))
        register_env(name, robot, "envs.spatial_end_to_end:SpatialEndToEndEnv", make, replace=replace)
    else:
        register_env(name, robot, "envs.end_to_end:EndToEndEnv",
                     _config_factory(name, robot, lambda **kw: _e2e_config(robot, **kw), defaults), replace=replace)


# the built-in envs, in this order
register_task_space_env("rabbit", "rabbit", RobotTraits(
    lateral=False, hidden=128, low_level="FL", train_slopes_deg=(0.0, 0.0), reference_gait_speed=0.8,
    physics_dt=0.001, reference_recording=dict(PLANAR_RECORDING)))
register_task_space_env("rabbit_real", "rabbit", variant="real")  # the thick-link geometry
register_task_space_env("walker2d", "walker2d", RobotTraits(
    lateral=False, hidden=128, low_level="FL", train_slopes_deg=(0.0, 0.0), reference_gait_speed=0.5,
    physics_dt=0.001, reference_recording=dict(PLANAR_RECORDING)))
register_end_to_end_env("rabbit_e2e", "rabbit")
register_end_to_end_env("walker2d_e2e", "walker2d")
# the 3D robot: TSID low level, mirrored lateral quantities (envs/spatial_env.py). Digit's committed
# references were recorded with the Python TSID before its regularisation was raised (w_reg 1e-7
# -> 1e-4, w_reg_wrench 1e-7 -> 1e-5, d09e670): kept as recorded, so the end-to-end env's reward
# and its trained policies stay as they were
register_spatial_env("digit", "digit", RobotTraits(
    lateral=True, hidden=256, low_level="TSID", train_slopes_deg=(0.0, 10.0), reference_gait_speed=0.8,
    physics_dt=0.001, reference_recording={"low_level": "python",
                                           "tsid": {"w_com_xy": 0.0, "w_reg": 1e-7, "w_reg_wrench": 1e-7}}))
register_end_to_end_env("digit_e2e", "digit")
ALL_ENVS = tuple(REGISTRY)


def robot_of(name: str) -> str:
    """The robot of registered env `name` (a robot name is its own)."""
    if name not in ENV_ROBOT:
        raise ValueError(f"unknown env {name!r}; expected one of {list(REGISTRY)}")
    return ENV_ROBOT[name]


def robot_traits(name: str) -> RobotTraits:
    """RobotTraits of a robot or of a registered env's robot."""
    return ROBOT_TRAITS[robot_of(name)]


def make_config(name: str, **overrides):
    """Default config of registered env `name` with overrides (unknown keys raise)."""
    if name not in REGISTRY:
        raise ValueError(f"unknown env {name!r}; expected one of {list(REGISTRY)}")
    return REGISTRY[name][1](**overrides)


def compiled_qp_overrides(name: str, compiled_qp: str) -> dict:
    """Config overrides that set env `name`'s compiled TSID QP solver (TSIDConfig.compiled_qp);
    {} for "" (the default). An env without a TSID is refused by name."""
    if not compiled_qp:
        return {}
    if not hasattr(make_config(name), "tsid"):
        raise ValueError(f"compiled_qp={compiled_qp!r} is a TSID setting; env {name!r} has no TSID "
                         f"(expected a 3D task-space env)")
    return {"tsid": {"compiled_qp": compiled_qp}}


def make_env(name: str, device: str = "cpu", **overrides):
    """Build registered env `name`; overrides go to its config."""
    cfg = make_config(name, **overrides)  # raises for an unknown name
    return env_class(name)(cfg, device=device)


# the numpy core under each env class (no torch, no TorchRL): what the Gymnasium adapter and
# deployment loops drive
CORES = {"envs.task_space:TaskSpaceEnv": "envs.task_space_core:TaskSpaceCore",
         "envs.spatial_env:SpatialEnv": "envs.spatial_core:SpatialCore",
         "envs.end_to_end:EndToEndEnv": "envs.end_to_end_core:EndToEndCore",
         "envs.spatial_end_to_end:SpatialEndToEndEnv": "envs.spatial_end_to_end_core:SpatialEndToEndCore"}


def make_core(name: str, **overrides):
    """The numpy core of registered env `name` with config overrides (imports neither torch nor
    TorchRL); ValueError for an env class without one in CORES."""
    if name not in REGISTRY:
        raise ValueError(f"unknown env {name!r}; expected one of {list(REGISTRY)}")
    path = CORES.get(REGISTRY[name][0])
    if path is None:
        with_core = sorted(n for n, (cls, _) in REGISTRY.items() if cls in CORES)
        raise ValueError(f"env {name!r} has no numpy core (its env class is not in envs.CORES); "
                         f"expected one of {with_core}")
    module, cls = path.split(":")
    return getattr(importlib.import_module(module), cls)(make_config(name, **overrides))


def env_class(name: str):
    """The EnvBase class of registered env `name` (imported on first use)."""
    if name not in REGISTRY:
        raise ValueError(f"unknown env {name!r}; expected one of {list(REGISTRY)}")
    module, cls = REGISTRY[name][0].split(":")
    return getattr(importlib.import_module(module), cls)


def hl_period(name: str, **overrides) -> float:
    """Seconds per HL step of registered env `name` with overrides: ticks_per_step x the physics
    step (physics_dt, or the robot model's timestep)."""
    cfg = make_config(name, **overrides)
    from envs.robots import get_robot, load_model  # noqa: PLC0415

    # a 3D robot's constants hold its step (SpatialConstants.physics_dt)
    dt = cfg.episode.physics_dt or robot_traits(name).physics_dt or getattr(get_robot(cfg.robot), "physics_dt", 0.0)
    if not dt:  # a registered robot without the trait: compile its model
        dt = float(load_model(cfg.robot, getattr(cfg, "variant", None))[0].opt.timestep)
    return cfg.episode.ticks_per_step * dt


def episode_steps_for(seconds: float, name: str, **overrides) -> int:
    """HL steps (at least 2) that cover `seconds` of env `name`."""
    return max(2, int(round(seconds / hl_period(name, **overrides))))


class EnvFactory:
    """Picklable factory of registered env `name` with overrides (validated now, not in a worker),
    for collectors' worker processes and Ray actors. The learning code adds its transforms on top
    (`tsl_rl.train.TrainingEnvFactory(EnvFactory(...), policy_cfg)`), so `envs` needs no trainer."""

    def __init__(self, name: str, **overrides):
        make_config(name, **overrides)
        self.name, self.overrides = name, overrides

    def __call__(self):
        return make_env(self.name, **self.overrides)

    def __repr__(self):
        return f"EnvFactory({self.name!r}, **{self.overrides!r})"
