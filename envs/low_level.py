"""Every task-space low level by name: what it solves, how it runs, which robots take it.

A low level maps the robot's state and one 1 kHz tick's task-space references to motor torques
plus counters, through one per-tick interface for every robot and formulation
(tsl_rl/control/interface.py; `TaskSpaceCoreBase._tick_loop`, envs/core.py, calls it):

    controller.control(world, stance, references) -> (torques (nu,) N m, entries saturated)
    controller.last_fallback -> bool   the tick used the documented fallback (info/ll_fallback)
    controller.reset(world)            called at every reset of world index `world`

The references are the formulation's: planar `PlanarReferences` (FL, ID-QP), 3D `TSIDTargets`
(TSID). The world gives the state (its MjData, ground normal, pinocchio state, index).

A compiled low level also runs a whole HL step (gait + controller + physics for all ticks) in one
call: the planar C FL (tsl_rl/control/fast.py) and the C++ TSID (tsl_rl/control/fast_tsid.py).
The planar one has neither a per-tick hook nor a torque queue: its `per_tick_twin` is the Python
low level with the same ticks, for trajectory dumps and randomized actuation delays. The compiled
TSID has both (its per-tick call and a queue in C++).

The config's `low_level` names one entry of LOW_LEVELS (planar: "fast", "reference", "idqp";
3D: "compiled", "python"); `register_low_level` adds a Python one.
"""

from collections.abc import Callable
from dataclasses import dataclass

PLANAR, SPATIAL = 2, 3  # LowLevelSpec.dims: the planar TaskSpaceCore, the 3D SpatialCore


@dataclass(frozen=True)
class LowLevelSpec:
    """One named low level."""

    controller: str  # the formulation, as figures and tables label it: "FL", "ID-QP", "TSID"
    compiled: bool  # a compiled loop runs the whole HL step (no Python per tick)
    dims: int  # PLANAR or SPATIAL: the cores that take it
    build: Callable  # build(core) -> the per-tick controller (the interface above)
    per_tick_twin: str = ""  # a compiled loop with no per-tick hook: the Python low level with its ticks


def _fl(core):
    from tsl_rl.control.fl import FeedbackLinearization  # noqa: PLC0415

    return FeedbackLinearization(core.model, core.task, core.cfg.fl)


def _idqp(core):
    from tsl_rl.control.idqp import InverseDynamicsQP, foot_half_length, model_friction  # noqa: PLC0415

    cfg, w0 = core.cfg, core.worlds[0]
    mu = cfg.idqp.mu or model_friction(core.model, core.task, w0.floor_geom, w0.foot_geom)
    sole = foot_half_length(core.model, w0.foot_geom) if core.task.flat_feet else 0.0
    return InverseDynamicsQP(core.model, core.task, cfg.fl.kp, cfg.fl.kd, cfg.idqp, mu, sole)


def _tsid(core):
    """The Python TSID (pinocchio + piqp) of the core's robot (its SpatialParts.make_tsid) about
    the standing pose of world 0 (posture task)."""
    from envs.robots import spatial_parts  # noqa: PLC0415

    return spatial_parts(core.cfg.robot).make_tsid(core.model, core.twin, core.cfg.tsid, core.worlds[0].state()[0])


def _tsid_compiled(core):
    """The compiled TSID, configured from the Python one, with solvers per world."""
    from tsl_rl.control import fast_tsid  # noqa: PLC0415

    if not fast_tsid.available():
        raise ImportError("low_level 'compiled' needs the built _fasttsid extension (`pip install -e .`); "
                          "or choose low_level='python'")
    return fast_tsid.FastTSID(_tsid(core), worlds=core.cfg.num_worlds)


LOW_LEVELS: dict[str, LowLevelSpec] = {
    # the planar compiled loop keeps the Python FL as its per-tick controller (same torques)
    "fast": LowLevelSpec("FL", compiled=True, dims=PLANAR, build=_fl, per_tick_twin="reference"),
    "reference": LowLevelSpec("FL", compiled=False, dims=PLANAR, build=_fl),
    "idqp": LowLevelSpec("ID-QP", compiled=False, dims=PLANAR, build=_idqp),
    "compiled": LowLevelSpec("TSID", compiled=True, dims=SPATIAL, build=_tsid_compiled),
    "python": LowLevelSpec("TSID", compiled=False, dims=SPATIAL, build=_tsid),
}
BUILT_IN = tuple(LOW_LEVELS)


def low_levels(dims: int | None = None) -> tuple[str, ...]:
    """Names of the low levels this process knows (of one core's `dims` if given)."""
    return tuple(n for n, s in LOW_LEVELS.items() if dims is None or s.dims == dims)


def low_level(name: str, dims: int | None = None) -> LowLevelSpec:
    """The spec of low level `name`; ValueError naming the known ones (of `dims`) otherwise."""
    spec = LOW_LEVELS.get(name)
    if spec is None or (dims is not None and spec.dims != dims):
        raise ValueError(f"low_level must be one of {low_levels(dims)}, got {name!r}")
    return spec


def per_tick_low_level(name: str) -> str:
    """The low level with the same ticks as `name` that runs them one by one with a per-tick hook
    and torque queue (`name` itself unless it is the planar compiled loop)."""
    return low_level(name).per_tick_twin or name


def register_low_level(name: str, factory: Callable, controller: str = "custom", dims: int = PLANAR,
                       replace: bool = False) -> None:
    """Add a Python per-tick low level: a config with `low_level=name` then runs factory(core) in
    the Python tick loop. factory(core) returns a tsl_rl.control.interface.LowLevel (the interface
    in this module's docstring; anything else is a TypeError when the env is built). A built-in one
    cannot be replaced; a registration lives in this process."""
    if dims not in (PLANAR, SPATIAL):
        raise ValueError(f"dims must be {PLANAR} (planar robots) or {SPATIAL} (3D robots), got {dims!r}")
    if name in BUILT_IN or (name in LOW_LEVELS and not replace):
        raise ValueError(f"low level {name!r} is already registered"
                         + ("" if name in BUILT_IN else "; pass replace=True to redefine it"))
    LOW_LEVELS[name] = LowLevelSpec(controller, compiled=False, dims=dims, build=factory)


def unregister_low_level(name: str) -> None:
    """Remove a registered (not built-in) low level."""
    if name in BUILT_IN:
        raise ValueError(f"low level {name!r} is built in")
    LOW_LEVELS.pop(name, None)
