"""The one call every task-space low level answers, planar or 3D, Python or compiled:

    controller.control(world, stance, references) -> (torques (nu,) N m, entries saturated this tick)
    controller.last_fallback -> bool   the tick used the documented fallback (info/ll_fallback)
    controller.reset(world=None)       forget solver state of world index `world` (all: None)

- `world`: the simulated world the tick runs in (envs/world.py's World or SpatialWorld): its MjData
  `d`, ground normal `normal`, pinocchio state `state()` and index `index` among the core's
  worlds (a controller with per-world solver state, such as the compiled TSID, keys it by that).
- `stance`: the stance leg, 0 left, 1 right.
- `references`: the tick's task-space references, whose type the formulation fixes: planar
  `PlanarReferences` (positions, rates and accelerations of the outputs of
  tsl_rl/control/outputs.py), 3D `tsl_rl.control.tsid.TSIDTargets`.

FL and ID-QP (planar) and TSID (3D, Python and compiled) implement it through the mixins below,
around their formulation-specific `__call__` (which tests and tools call directly). The envs'
Python tick loop (envs/core.py) calls `control` only. A wrapper (a recorder, a counter) defines
`control` itself: one that only forwards attributes would be bypassed.
"""

from typing import NamedTuple

import numpy as np

STANCE_NAMES = ("left", "right")  # stance index -> the 3D formulations' stance mode


class PlanarReferences(NamedTuple):
    """One tick's references of the planar outputs (tsl_rl.control.outputs.PlanarOutputs order)."""

    y: np.ndarray
    yd: np.ndarray
    ydd: np.ndarray


class LowLevel:
    """Base of the low levels (the module docstring's interface)."""

    last_fallback: bool = False

    def control(self, world, stance: int, references):
        raise NotImplementedError(f"{type(self).__name__} does not implement LowLevel.control")

    def reset(self, world: int | None = None) -> None:
        """Forget solver state (default: a controller without any)."""


class PlanarLowLevel(LowLevel):
    """A planar formulation: `__call__(d, stance, normal, y_d, yd_d, ydd_d)`."""

    def control(self, world, stance: int, references: PlanarReferences):
        return self(world.d, stance, world.normal, references.y, references.yd, references.ydd)


class SpatialLowLevel(LowLevel):
    """A 3D formulation: `__call__(q, v, stance name, TSIDTargets)` on the world's pinocchio state."""

    def control(self, world, stance: int, references):
        return self(*world.state(), STANCE_NAMES[stance], references)


def check_low_level(controller, name: str):
    """`controller` if it answers the interface, else TypeError naming the low level: its class
    defines `control` (not found through an instance's __getattr__ forwarding, which would bypass
    a wrapper) and it has `last_fallback` and `reset`. A registered factory must return one
    (envs.register_low_level); the cores check every controller set on them."""
    missing = [m for m, ok in (("control (defined by its class)", callable(getattr(type(controller), "control", None))),
                               ("reset", callable(getattr(controller, "reset", None))),
                               ("last_fallback", hasattr(controller, "last_fallback"))) if not ok]
    if missing:
        raise TypeError(f"low level {name!r}: a {type(controller).__name__} lacks {', '.join(missing)}; expected "
                        f"control(world, stance, references), reset(world) and a last_fallback flag "
                        f"(tsl_rl.control.interface.LowLevel)")
    return controller
