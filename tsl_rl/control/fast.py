"""Fast low level: the C port of one HL step (gait + FL + physics ticks), driven through ctypes.

The C library (`_fastll.c`, built at install time by setup.py) runs, for one world, the same
per-tick sequence as the reference Python path: touchdown check, gait references, task-space
feedback linearization, torque clipping, push, mj_step2 + mj_step1. The gait state lives in a
ctypes struct per world; `FastLowLevel` converts from and to the reference `Gait` so tests can
compare both paths on identical states.
"""

import ctypes
import importlib.util
from pathlib import Path

import mujoco  # noqa: F401  (loads libmujoco, which the C library links by soname)
import numpy as np

from tsl_rl.control.fl import FLConfig
from tsl_rl.control.outputs import PlanarTaskModel
from tsl_rl.gait import Gait, GaitConfig

_D = ctypes.c_double
_I = ctypes.c_int
MAXU, MAXY = 16, 6


class TslParams(ctypes.Structure):
    """Mirror of the C struct TslParams (field order and types must match)."""

    _fields_ = [("base_site", _I), ("torso_body", _I), ("root_body", _I),
                ("foot_body", _I * 2), ("foot_site", _I * 2), ("foot_geom", _I * 2), ("floor_geom", _I),
                ("flat_feet", _I), ("n_out", _I), ("nu", _I), ("height_follows_slope", _I), ("act_dof", _I * MAXU),
                ("foot_radius", _D * 2), ("torque_limit", _D * MAXU), ("kp", _D * MAXY), ("kd", _D * MAXY),
                ("T", _D), ("clearance", _D), ("H_nom", _D), ("z_off", _D), ("td_min", _D), ("freeze", _D),
                ("v_late", _D), ("w_filt", _D), ("dt", _D), ("mass", _D)]


class TslGait(ctypes.Structure):
    """Mirror of the C struct TslGait: gait state and per-world bookkeeping."""

    _fields_ = [("t", _D), ("t_plan", _D), ("z0", _D), ("v_land", _D), ("alpha", _D), ("tan_alpha", _D),
                ("cx", _D * 6), ("command", _D * 4), ("fx", _D * 3), ("fv", _D * 3), ("normal", _D * 3),
                ("stance_start", _D * 3), ("slip_max", _D), ("L_td", _D),
                ("push_force", _D * 3), ("push_t0", _D), ("push_t1", _D),
                ("stance", _I), ("n_steps", _I), ("n_scuffs", _I), ("pad", _I)]


class TslOut(ctypes.Structure):
    """Mirror of the C struct TslOut: counters of one HL step."""

    _fields_ = [("saturated", _I), ("non_foot", _I), ("touchdowns", _I), ("ticks", _I)]


def extension_path(name: str) -> Path:
    """The built library tsl_rl.control.<name> (beside this file in an editable install)."""
    found = sorted(Path(__file__).parent.glob(f"{name}*.so"))
    if found:
        return found[0]
    spec = importlib.util.find_spec(f"tsl_rl.control.{name}")
    if spec is None or spec.origin is None:
        raise ImportError(f"tsl_rl's compiled low level ({name}) is not built; reinstall with `pip install -e .`")
    return Path(spec.origin)


def _library_path() -> Path:
    return extension_path("_fastll")


_LIB = None


def library() -> ctypes.CDLL:
    """The loaded C library (loaded once per process)."""
    global _LIB
    if _LIB is None:
        lib = ctypes.CDLL(str(_library_path()))
        lib.tsl_hl_step.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.POINTER(TslParams),
                                    ctypes.POINTER(TslGait), ctypes.POINTER(_D), _I, ctypes.POINTER(TslOut)]
        lib.tsl_hl_step.restype = _I
        lib.tsl_fl_torque.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.POINTER(TslParams),
                                      ctypes.POINTER(TslGait)] + [ctypes.POINTER(_D)] * 5
        lib.tsl_fl_torque.restype = _I
        lib.tsl_readout.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.POINTER(TslParams),
                                    ctypes.POINTER(TslGait), ctypes.c_void_p]
        lib.tsl_readout.restype = None
        _LIB = lib
    return _LIB


def available() -> bool:
    """True when the compiled library can be loaded."""
    try:
        library()
    except OSError:
        return False
    except ImportError:
        return False
    return True


class FastLowLevel:
    """C low level for one robot model; one TslGait per world."""

    def __init__(self, model: mujoco.MjModel, task: PlanarTaskModel, gait: GaitConfig, fl: FLConfig,
                 floor_geom: int, foot_geoms: tuple[int, int]):
        self.lib = library()
        self.model = model
        p = TslParams()
        p.base_site, p.torso_body = task.base_site, task.torso_body
        p.root_body = int(model.body_rootid[task.torso_body])
        p.foot_body[:], p.foot_site[:], p.foot_geom[:] = task.foot_body, task.foot_site, foot_geoms
        p.floor_geom = floor_geom
        p.flat_feet, p.n_out, p.nu = int(task.flat_feet), task.n_outputs, model.nu
        p.height_follows_slope = int(gait.height_follows_slope)
        if model.nu > MAXU or task.n_outputs > MAXY:
            raise ValueError(f"fast low level supports <= {MAXU} actuators and {MAXY} outputs")
        for i, (dof, lim) in enumerate(zip(task.act_dof, task.torque_limit, strict=True)):
            p.act_dof[i], p.torque_limit[i] = dof, lim
        p.foot_radius[:] = task.foot_radius
        for i, (kp, kd) in enumerate(zip(fl.kp, fl.kd, strict=True)):
            p.kp[i], p.kd[i] = kp, kd
        p.T, p.clearance, p.H_nom = gait.step_duration, gait.swing_clearance, gait.nominal_height
        p.z_off, p.td_min, p.freeze = gait.landing_offset, gait.touchdown_min_phase, gait.freeze_phase
        p.v_late, p.w_filt, p.dt = gait.late_descent_speed, gait.filter_omega, float(model.opt.timestep)
        p.mass = float(model.body_subtreemass[p.root_body])
        self.params = p
        self._m = model._address
        self._cmd = (_D * 4)()
        self.out = TslOut()
        self._y = [(_D * MAXY)() for _ in range(3)]
        self._u, self._raw = (_D * MAXU)(), (_D * MAXU)()

    @staticmethod
    def state_from_gait(g: Gait, normal, stance_start, slip_max: float = 0.0, L_td: float = 0.0) -> TslGait:
        """TslGait holding the reference Gait's state (plus world bookkeeping)."""
        s = TslGait()
        s.t, s.t_plan, s.z0, s.v_land = g.t, g._t_plan, g.z0, g.v_land
        s.alpha, s.tan_alpha = g.alpha, g.tan_alpha
        s.cx[:], s.command[:] = g._cx, g.command
        for i, f in enumerate((g.f_pitch, g.f_dh, g.f_px)):
            s.fx[i], s.fv[i] = f.x, f.v
        s.normal[:], s.stance_start[:] = list(normal), list(stance_start)
        s.slip_max, s.L_td = slip_max, L_td
        s.stance, s.n_steps, s.n_scuffs = g.stance, g.n_steps, g.n_scuffs
        return s

    def hl_step(self, d: mujoco.MjData, state: TslGait, command, n_ticks: int, model=None) -> TslOut:
        """Run one HL step of n_ticks for data d (post-mj_step1 state) from `state`; `model`: the
        world's own MjModel (domain randomization; same structure), else the one given at init."""
        self._cmd[:] = [float(c) for c in command]
        m = self._m if model is None else model._address
        rc = self.lib.tsl_hl_step(m, d._address, ctypes.byref(self.params), ctypes.byref(state),
                                  self._cmd, n_ticks, ctypes.byref(self.out))
        if rc != 0:
            raise RuntimeError(f"tsl_hl_step failed with code {rc} (model too large for the C buffers?)")
        return self.out

    def readout(self, d: mujoco.MjData, state: TslGait, out: np.ndarray, model=None) -> None:
        """Fill out (15,) float64 with the post-step readout (layout of World.readout)."""
        m = self._m if model is None else model._address
        self.lib.tsl_readout(m, d._address, ctypes.byref(self.params), ctypes.byref(state),
                             out.ctypes.data)

    def torque(self, d: mujoco.MjData, state: TslGait, y, yd, ydd):
        """FL torques (clipped, raw) and the saturation flag for given references (tests)."""
        for buf, vals in zip(self._y, (y, yd, ydd), strict=True):
            buf[:len(vals)] = [float(v) for v in vals]
        sat = self.lib.tsl_fl_torque(self._m, d._address, ctypes.byref(self.params), ctypes.byref(state),
                                     *self._y, self._u, self._raw)
        nu = self.params.nu
        return np.array(self._u[:nu]), np.array(self._raw[:nu]), bool(sat)
