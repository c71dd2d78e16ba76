"""Compiled TSID for the 3D robot (Digit), driven through ctypes: the QP of
tsl_rl.control.tsid.TaskSpaceID (same formulation, same counters, same fallback) on pinocchio's
C++ API and a QP solver library (TSIDConfig.compiled_qp: ProxQP's dense solver, or eiquadprog's
active-set solver), plus one HL step of the 3D gait + TSID + MuJoCo ticks in C++ (`_fasttsid.cpp`,
built at install time by setup.py).

`FastTSID(reference)` copies everything from a configured Python `TaskSpaceID` (the readable
reference and test oracle): the pinocchio model is rebuilt joint by joint in C++ from the Python
twin, and the task weights, limits, toe map and posture from the reference's attributes. It has
the reference's call interface (`tsid(q, v, stance, targets) -> (tau, saturated)`, `reset`,
`last_fallback`, `last_wrench`, `n_solves`, `n_fallbacks`, `n_resetups`), and `hl_step` runs a
whole HL step of one world in C++ (no Python per tick).
"""

import ctypes
import sys
from pathlib import Path

import mujoco  # noqa: F401  (loads libmujoco, which the library links by soname)
import numpy as np
import pinocchio as pin  # noqa: F401  (loads libpinocchio_default, linked by soname)

from tsl_rl.control.fast import extension_path
from tsl_rl.control.interface import STANCE_NAMES, SpatialLowLevel
from tsl_rl.control.tsid import COMPILED_QP_SOLVERS, STANCE_MODES, TaskSpaceID, TSIDTargets
from tsl_rl.gait import GaitConfig
from tsl_rl.gait3d import Gait3D

_D, _I, _L = ctypes.c_double, ctypes.c_int, ctypes.c_long
MAXV, MAXU, MAXDELAY = 32, 24, 16
JOINT_TYPES = {"JointModelFreeFlyer": 0, "JointModelRX": 1, "JointModelRY": 2, "JointModelRZ": 3,
               "JointModelRevoluteUnaligned": 4}


class FtParams(ctypes.Structure):
    """Mirror of the C struct FtParams (field order and types must match)."""

    _fields_ = [(n, _D) for n in ("kp_torso", "kd_torso", "kp_height", "kd_height", "kp_com", "kd_com", "kp_swing",
                                  "kd_swing", "kp_posture", "kd_posture", "w_torso", "w_height", "w_com_xy",
                                  "w_swing", "w_reg", "w_reg_wrench", "mu")] + [
        ("cop_double", _D * 2), ("cop_single", _D * 2), ("f_min", _D), ("eps_abs", _D), ("eps_rel", _D),
        ("toe_T", _D * 4), ("toe_motor_limit", _D), ("limit", _D * MAXU), ("posture_v", _D * MAXV),
        ("w_posture", _D * MAXV), ("G", _D * (MAXV * MAXV)),
        ("max_iter", _I), ("nv", _I), ("nr", _I), ("nu", _I), ("n_toe", _I), ("foot_frame", _I * 2),
        ("base_frame", _I), ("act_r", _I * MAXU), ("q_of_r", _I * MAXV), ("v_of_r", _I * MAXV),
        ("toe_pairs", _I * 4)]


class FtTargets(ctypes.Structure):
    """Mirror of the C struct FtTargets (one tick's references, tsl_rl.control.tsid.TSIDTargets)."""

    _fields_ = [("torso_rpy", _D * 3), ("base_height", _D), ("base_height_rate", _D), ("com_xy", _D * 2),
                ("swing_pos", _D * 3), ("swing_vel", _D * 3), ("swing_acc", _D * 3), ("swing_rot", _D * 9),
                ("has_com", _I), ("has_swing", _I), ("swing_xy_from_com", _I), ("has_swing_rot", _I)]


class FtResult(ctypes.Structure):
    """Mirror of the C struct FtResult."""

    _fields_ = [("wrench", _D * 12), ("saturated", _I), ("fallback", _I), ("fresh", _I), ("iterations", _I)]


class FtGaitParams(ctypes.Structure):
    """Mirror of the C struct FtGaitParams (GaitConfig + the world's MuJoCo ids)."""

    _fields_ = [(n, _D) for n in ("T", "clearance", "H_nom", "z_off", "td_min", "freeze", "v_late", "w_filt",
                                  "dt")] + [
        ("torso_body", _I), ("sole_site", _I * 2), ("foot_geom", _I * 2), ("floor_geom", _I), ("nu", _I),
        ("height_follows_slope", _I)]


class FtGait(ctypes.Structure):
    """Mirror of the C struct FtGait: a Gait3D's state, the world's push and its torque queue."""

    _fields_ = [(n, _D) for n in ("t", "t_plan", "z0", "alpha", "tan_alpha")] + [
        ("cx", _D * 6), ("cy", _D * 6), ("command", _D * 4), ("v_land", _D * 2), ("f_pitch", _D * 2),
        ("f_dh", _D * 2), ("push_force", _D * 3), ("push_t0", _D), ("push_t1", _D), ("swing_rot", _D * 9),
        ("queue", _D * (MAXDELAY * MAXU)), ("stance", _I), ("n_steps", _I), ("delay", _I), ("q_len", _I),
        ("q_head", _I), ("pad", _I)]


class FtOut(ctypes.Structure):
    """Mirror of the C struct FtOut: counters of one HL step."""

    _fields_ = [("last_wrench", _D * 12), ("saturated", _I), ("non_foot", _I), ("fallbacks", _I),
                ("touchdowns", _I), ("resetups", _I), ("solves", _I), ("last_fallback", _I), ("pad", _I)]


def _library_path() -> Path:
    return extension_path("_fasttsid")


def _load_eiquadprog() -> None:
    """Load libeiquadprog (the `eiquadprog` wheel's, under a cmeel.prefix on sys.path) with global
    symbols, so the library, which links it by soname, resolves it (it has no Python module that
    would load it, as `import pinocchio` loads libpinocchio_default)."""
    for entry in sys.path:
        lib = Path(entry or ".") / "cmeel.prefix" / "lib" / "libeiquadprog.so"
        if lib.exists():
            ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)
            return
    raise ImportError("the compiled TSID needs libeiquadprog.so from the `eiquadprog` wheel (a dependency of "
                      "tsl-rl: `pip install -e .`); no cmeel.prefix/lib/libeiquadprog.so on sys.path")


_LIB = None
_P = ctypes.POINTER


def library() -> ctypes.CDLL:
    """The loaded C++ library (loaded once per process)."""
    global _LIB
    if _LIB is None:
        _load_eiquadprog()
        lib = ctypes.CDLL(str(_library_path()))
        vp, dp = ctypes.c_void_p, _P(_D)
        sig = {"ft_new": ([_D, _D, _D], vp), "ft_free": ([vp], None),
               "ft_add_joint": ([vp, _I, _I, dp, dp, dp, ctypes.c_char_p], _I),
               "ft_add_frame": ([vp, ctypes.c_char_p, _I, dp], _I), "ft_finalize": ([vp, dp], _I),
               "ft_terms": ([vp, dp, dp, dp, dp], None), "ft_configure": ([vp, _P(FtParams), _I], _I),
               "ft_reset": ([vp, _I], None), "ft_set_solver": ([vp, _I], _I), "ft_counters": ([vp, _P(_L)], None),
               "ft_solve_seconds": ([vp], _D),
               "ft_solve": ([vp, _I, dp, dp, _I, _P(FtTargets), dp, _P(FtResult)], _I),
               "ft_hl_step": ([vp, _I, vp, vp, _P(FtGaitParams), _P(FtGait), _I, _P(FtOut)], _I)}
        for name, (args, res) in sig.items():
            try:
                fn = getattr(lib, name)
            except AttributeError as e:  # a library built from older sources
                raise ImportError(f"{_library_path()} has no {name}: it was built from older sources; "
                                  f"rebuild it with `pip install -e .`") from e
            fn.argtypes, fn.restype = args, res
        _LIB = lib
    return _LIB


def available() -> bool:
    """True when the compiled library can be loaded."""
    try:
        library()
    except (OSError, ImportError):
        return False
    return True


def _ptr(a: np.ndarray):
    return a.ctypes.data_as(_P(_D))


def _placement(M: "pin.SE3") -> np.ndarray:
    return np.concatenate([np.asarray(M.rotation, float).ravel(), np.asarray(M.translation, float)])


class FastTSID(SpatialLowLevel):
    """Compiled twin of a configured `TaskSpaceID` (see the module docstring; the low-level
    interface: tsl_rl/control/interface.py)."""

    def __init__(self, reference: TaskSpaceID, worlds: int = 1):
        self.lib = library()
        self.reference = reference
        model = reference.twin.model
        g = np.asarray(model.gravity.linear, float)
        self._h = self.lib.ft_new(*g)
        if not self._h:
            raise RuntimeError("ft_new failed")
        for j in range(1, model.njoints):
            jm = model.joints[j]
            kind = JOINT_TYPES.get(jm.shortname())
            if kind is None:
                raise ValueError(f"compiled TSID: joint {model.names[j]!r} of type {jm.shortname()} is not supported; "
                                 f"expected one of {sorted(JOINT_TYPES)}")
            axis = np.asarray(jm.extract().axis if kind == 4 else np.zeros(3), float)
            inr = model.inertias[j]
            inertia = np.concatenate([[inr.mass], np.asarray(inr.lever, float), np.asarray(inr.inertia, float).ravel()])
            got = self.lib.ft_add_joint(self._h, int(model.parents[j]), kind, _ptr(axis),
                                        _ptr(_placement(model.jointPlacements[j])), _ptr(inertia),
                                        model.names[j].encode())
            if got != j:
                raise RuntimeError(f"compiled TSID: joint {model.names[j]!r} got index {got}, expected {j}")
        frames = [reference.base, *reference.feet]
        self._frame = {}
        for fid in frames:
            f = model.frames[fid]
            self._frame[fid] = self.lib.ft_add_frame(self._h, f.name.encode(), int(f.parentJoint),
                                                     _ptr(_placement(f.placement)))
        armature = np.ascontiguousarray(model.armature, float)
        if self.lib.ft_finalize(self._h, _ptr(armature)) != model.nv:
            raise ValueError(f"compiled TSID supports at most {MAXV} velocity dofs, got {model.nv}")
        self.params = self._params(reference)
        if worlds < 1:
            raise ValueError(f"worlds must be >= 1, got {worlds}")
        self.worlds = int(worlds)
        if self.lib.ft_configure(self._h, ctypes.byref(self.params), self.worlds) != 0:
            raise ValueError("compiled TSID: ft_configure rejected the parameters (sizes)")
        self.qp_solver = reference.cfg.compiled_qp
        if self.lib.ft_set_solver(self._h, COMPILED_QP_SOLVERS[self.qp_solver]) != 0:
            raise ValueError(f"compiled TSID: the library does not take QP solver {self.qp_solver!r}")
        self.nu, self.limit = reference.nu, reference.limit
        self.last_fallback, self.last_wrench = False, np.zeros(12)
        self.last_iterations = 0
        self._tg, self._res = FtTargets(), FtResult()
        self._tau = np.zeros(self.nu)
        self._counters = (_L * 3)()

    def _params(self, r: TaskSpaceID) -> FtParams:
        cfg, p = r.cfg, FtParams()
        for name in ("kp_torso", "kd_torso", "kp_height", "kd_height", "kp_com", "kd_com", "kp_swing", "kd_swing",
                     "kp_posture", "kd_posture", "w_torso", "w_height", "w_com_xy", "w_swing", "w_reg",
                     "w_reg_wrench", "f_min", "max_iter"):
            setattr(p, name, getattr(cfg, name))
        p.eps_abs, p.eps_rel = cfg.prox_eps_abs, 0.0
        p.mu = r.mu
        p.cop_double[:], p.cop_single[:] = r.cop, cfg.single_support_cop
        if r.nu > MAXU or r.nr > MAXV or len(r.toe_pairs) > 2:
            raise ValueError(f"compiled TSID supports <= {MAXU} actuators, {MAXV} reduced dofs and 2 toe pairs")
        p.nv, p.nr, p.nu, p.n_toe = r.nv, r.nr, r.nu, len(r.toe_pairs)
        p.toe_T[:] = r.toe_T.ravel()
        p.toe_motor_limit = r.toe_motor_limit
        p.limit[:r.nu] = r.limit
        p.posture_v[:r.nr] = r.posture_v
        p.w_posture[6:r.nr] = r.w_posture
        p.G[:r.nv * r.nr] = np.ascontiguousarray(r.G, float).ravel()
        p.act_r[:r.nu] = r.act_r
        p.q_of_r[6:r.nr] = r._qr
        p.v_of_r[:r.nr] = r.twin.free_v
        for k, (ip, ir) in enumerate(r.toe_pairs):
            p.toe_pairs[2 * k], p.toe_pairs[2 * k + 1] = ip, ir
        frames = [self._frame[f] for f in (r.base, *r.feet)]
        p.base_frame, p.foot_frame[0], p.foot_frame[1] = frames
        return p

    def __del__(self):
        h, self._h = getattr(self, "_h", None), None
        if h:
            self.lib.ft_free(h)

    def reset(self, world: int | None = None) -> None:
        """Forget the solvers' warm starts of `world` (all when None), as TaskSpaceID.reset: a
        world's solver state then depends on its own episode only (exact resume)."""
        self.lib.ft_reset(self._h, -1 if world is None else self._world(world))

    def _world(self, world: int) -> int:
        if not 0 <= world < self.worlds:
            raise ValueError(f"world must be in [0, {self.worlds}), got {world}")
        return int(world)

    def _count(self, k: int) -> int:
        self.lib.ft_counters(self._h, self._counters)
        return int(self._counters[k])

    n_solves = property(lambda self: self._count(0))
    n_fallbacks = property(lambda self: self._count(1))
    n_resetups = property(lambda self: self._count(2))
    solve_seconds = property(lambda self: float(self.lib.ft_solve_seconds(self._h)), doc="time inside the C++ solve")

    def terms(self, q, v) -> tuple[np.ndarray, np.ndarray]:
        """Mass matrix (nv, nv) and nonlinear effects (nv,) from the C++ model (tests)."""
        nv = self.reference.nv
        M, h = np.zeros((nv, nv)), np.zeros(nv)
        q, v = np.ascontiguousarray(q, float), np.ascontiguousarray(v, float)
        self.lib.ft_terms(self._h, _ptr(q), _ptr(v), _ptr(M), _ptr(h))
        return M, h

    def control(self, world, stance: int, references: TSIDTargets):
        """The interface's tick on `world`'s state, with that world's solvers (world.index)."""
        return self(*world.state(), STANCE_NAMES[stance], references, world=world.index)

    def __call__(self, q, v, stance: str, targets: TSIDTargets, world: int = 0):
        """Torques (nu,) for pinocchio state (q, v), as TaskSpaceID.__call__; `world` picks the
        solvers (warm starts) of that world."""
        if stance not in STANCE_MODES:
            raise ValueError(f"stance must be one of {STANCE_MODES}, got {stance!r}")
        tg = self._tg
        tg.torso_rpy[:] = [float(x) for x in targets.torso_rpy]
        tg.base_height, tg.base_height_rate = float(targets.base_height), float(targets.base_height_rate)
        tg.has_com = targets.com_xy is not None
        if tg.has_com:
            tg.com_xy[:] = [float(x) for x in targets.com_xy]
        tg.has_swing = targets.swing_pos is not None
        if tg.has_swing:
            tg.swing_pos[:] = [float(x) for x in targets.swing_pos]
            for field, val in (("swing_vel", targets.swing_vel), ("swing_acc", targets.swing_acc)):
                getattr(tg, field)[:] = [0.0] * 3 if val is None else [float(x) for x in val]
        tg.has_swing_rot = targets.swing_rot is not None
        if tg.has_swing_rot:
            tg.swing_rot[:] = np.asarray(targets.swing_rot, float).ravel().tolist()
        tg.swing_xy_from_com = bool(targets.swing_xy_from_com)
        q, v = np.ascontiguousarray(q, float), np.ascontiguousarray(v, float)
        tau = np.zeros(self.nu)
        self.lib.ft_solve(self._h, self._world(world), _ptr(q), _ptr(v), STANCE_MODES.index(stance),
                          ctypes.byref(tg), _ptr(tau), ctypes.byref(self._res))
        self.last_fallback = bool(self._res.fallback)
        self.last_fresh = bool(self._res.fresh)
        self.last_iterations = int(self._res.iterations)
        if not self.last_fallback:
            self.last_wrench[:] = self._res.wrench
        return tau, bool(self._res.saturated)

    # ------------------------------------------------------------------ whole HL steps
    @staticmethod
    def gait_params(gait: GaitConfig, model: mujoco.MjModel, torso: int, soles, foot_geoms, floor_geom: int,
                    ) -> FtGaitParams:
        P = FtGaitParams()
        P.T, P.clearance, P.H_nom = gait.step_duration, gait.swing_clearance, gait.nominal_height
        P.z_off, P.td_min, P.freeze = gait.landing_offset, gait.touchdown_min_phase, gait.freeze_phase
        P.v_late, P.w_filt, P.dt = gait.late_descent_speed, gait.filter_omega, float(model.opt.timestep)
        P.torso_body, P.floor_geom, P.nu = torso, floor_geom, model.nu
        P.height_follows_slope = int(gait.height_follows_slope)
        P.sole_site[:], P.foot_geom[:] = list(soles), list(foot_geoms)
        return P

    @staticmethod
    def gait_to_struct(g: Gait3D, s: FtGait) -> None:
        """Copy a Gait3D's state into s (the push and queue fields are the caller's)."""
        s.t, s.t_plan, s.z0, s.alpha, s.tan_alpha = g.t, g._t_plan, g.z0, g.alpha, g.tan_alpha
        s.cx[:], s.cy[:] = [float(c) for c in g._c[0]], [float(c) for c in g._c[1]]
        s.command[:], s.v_land[:] = g.command, [float(x) for x in g.v_land]
        s.f_pitch[:], s.f_dh[:] = (g.f_pitch.x, g.f_pitch.v), (g.f_dh.x, g.f_dh.v)
        s.stance, s.n_steps = g.stance, g.n_steps

    @staticmethod
    def struct_to_gait(s: FtGait, g: Gait3D) -> None:
        """Copy the gait state of s back into a Gait3D."""
        g.t, g._t_plan, g.z0 = s.t, s.t_plan, s.z0
        g._c = [tuple(s.cx), tuple(s.cy)]
        g.f_pitch.x, g.f_pitch.v = s.f_pitch
        g.f_dh.x, g.f_dh.v = s.f_dh
        g.stance, g.n_steps = s.stance, s.n_steps

    def hl_step(self, world: int, m: mujoco.MjModel, d: mujoco.MjData, params: FtGaitParams, state: FtGait,
                n_ticks: int) -> FtOut:
        """n_ticks of (touchdown, gait references, TSID, delay, push, mj_step) for one world in C++."""
        out = FtOut()
        rc = self.lib.ft_hl_step(self._h, self._world(world), m._address, d._address, ctypes.byref(params),
                                 ctypes.byref(state), n_ticks, ctypes.byref(out))
        if rc != 0:
            raise RuntimeError(f"ft_hl_step failed with code {rc} (model sizes or delay > {MAXDELAY - 1} ticks)")
        self.last_fallback = bool(out.last_fallback)
        if out.solves and not self.last_fallback:
            self.last_wrench[:] = out.last_wrench
        return out

