"""Trajectory dumps: every LL tick of an evaluation (states, torques, task-space references and
actuals, contacts) plus the HL steps, in one columnar .npz file for offline analysis.

    rec = TrajectoryRecorder(env)          # TaskSpaceEnv (low_level "reference" or "idqp") or SpatialEnv
    logs = tsl_rl.rollout.rollout(env, policy, steps)
    rec.save("run.npz", logs)

Schema (also stored in the file as JSON text under "schema"): each key is one column; rows of
"tick/*" are LL ticks of all worlds in stepping order, rows of "hl/*" are HL steps (T, N, ...).

    tick/world      (R,)      int, world index
    tick/hl_step    (R,)      int, HL step of the episode (0-based)
    tick/t          (R,)      s, the world's simulation time before the tick
    tick/stance     (R,)      int, 0 left / 1 right stance leg
    tick/qpos       (R, nq)   MuJoCo qpos before the tick (free joint: w x y z quaternion)
    tick/qvel       (R, nv)   MuJoCo qvel before the tick
    tick/tau        (R, nu)   N m, the LL torques of the tick (actuator order)
    tick/y_ref      (R, ny)   task-space references, names in the schema's "outputs"
    tick/y          (R, ny)   the same outputs measured before the tick
    tick/contact    (R, 2)    1.0 where the left / right foot touches the ground
    tick/fallback   (R,)      1.0 where the LL used its documented fallback (ID-QP, TSID)
    hl/<key>        (T, N, .) tsl_rl.rollout.rollout's logs: observation, action, reward, done,
                              terminated, info/*, terms/*

Planar outputs (TaskSpaceEnv, see tsl_rl.control.outputs): torso pitch [rad], base height above
the stance contact [m], swing x and z relative to the base [m] (+ swing and stance foot pitch
[rad] for flat feet). Digit outputs: torso roll, pitch, yaw [rad], base height [m, world z],
swing sole x, y relative to the CoM and z [m, world]. The fast (C) low level has no per-tick
hook: record with low_level="reference" (the same rollout to 1e-5, tests/test_fast_ll.py).
"""

import json
from pathlib import Path

import numpy as np

from tsl_rl.io import atomic_write_bytes

PLANAR_OUTPUTS = ("torso_pitch", "base_height", "swing_x", "swing_z")
FLAT_FOOT_OUTPUTS = ("swing_foot_pitch", "stance_foot_pitch")
DIGIT_OUTPUTS = ("torso_roll", "torso_pitch", "torso_yaw", "base_height", "swing_x_rel_com", "swing_y_rel_com",
                 "swing_z")


class TrajectoryRecorder:
    """Records every LL tick of `env` from now on: it wraps the env's low level (its `control`,
    tsl_rl/control/interface.py), which names the world (world.index) of each tick."""

    def __init__(self, env):
        self.env = env
        self.rows: dict[str, list] = {k: [] for k in ("world", "hl_step", "t", "stance", "qpos", "qvel", "tau",
                                                       "y_ref", "y", "contact", "fallback")}
        self.digit = hasattr(env, "twin")
        if self.digit:
            self.outputs = DIGIT_OUTPUTS
        else:
            if getattr(env, "fast", None) is not None:
                raise ValueError("the fast (C) low level has no per-tick hook: build the env with "
                                 "low_level='reference' (same rollout) or 'idqp' to record trajectories")
            self.outputs = PLANAR_OUTPUTS + (FLAT_FOOT_OUTPUTS if env.task.flat_feet else ())
        # wrapped, the Digit controller is no longer the bare compiled one: its HL steps take the
        # Python tick loop (SpatialCore._compiled_step)
        self._ctl = env.controller
        env.controller = self

    def __getattr__(self, name):  # the env reads counters (last_fallback ...) through the wrapper
        return getattr(self._ctl, name)

    def control(self, world, stance: int, refs):
        """The low-level interface (tsl_rl/control/interface.py): the wrapped controller's tick,
        recorded."""
        d = world.d
        out = self._ctl.control(world, stance, refs)
        r = self.rows
        r["world"].append(world.index)
        r["hl_step"].append(int(self.env.episode_step[world.index]))
        r["t"].append(float(d.time))
        r["qpos"].append(d.qpos.copy())
        r["qvel"].append(d.qvel.copy())
        r["tau"].append(np.array(out[0], float))
        r["fallback"].append(float(self._ctl.last_fallback))
        if self.digit:
            r["y_ref"].append(np.concatenate([refs.torso_rpy, [refs.base_height],
                                              refs.swing_pos if refs.swing_pos is not None else np.full(3, np.nan)]))
            r["y"].append(self._digit_actual(world, stance))
            r["contact"].append([float(world.foot_force(0) > 0), float(world.foot_force(1) > 0)])
        else:
            r["y_ref"].append(np.array(refs.y, float))
            r["y"].append(np.array(self._ctl.outputs.measure(d, stance, world.normal)[0], float))
            r["contact"].append([float(world.foot_in_contact(0)), float(world.foot_in_contact(1))])
        r["stance"].append(stance)
        return out

    @staticmethod
    def _digit_actual(w, stance: int) -> np.ndarray:
        from envs.spatial_core import torso_rpy  # noqa: PLC0415  (imports pinocchio)

        sw = w.sole_pos(1 - stance)
        com = w.com()
        return np.array([*torso_rpy(w.d.qpos[3:7]), w.d.qpos[2], sw[0] - com[0], sw[1] - com[1], sw[2]])

    def schema(self) -> dict:
        return {"format": "tsl-rl trajectory dump v1 (see envs/trajectory.py)", "outputs": list(self.outputs),
                "env": type(self.env).__name__, "ticks_per_step": int(self.env.cfg.episode.ticks_per_step),
                "dt_tick_s": float(self.env.model.opt.timestep),
                "actuators": [self.env.model.actuator(k).name for k in range(self.env.model.nu)]}

    def arrays(self) -> dict:
        """The tick columns as numpy arrays (key 'tick/<name>')."""
        ints = {"world", "hl_step", "stance"}
        return {f"tick/{k}": np.asarray(v, dtype=np.int64 if k in ints else float) for k, v in self.rows.items()}

    def save(self, path, logs: dict | None = None) -> Path:
        """Write the ticks (and rollout logs as hl/*) to `path` (.npz), atomically."""
        import io  # noqa: PLC0415

        cols = self.arrays()
        for k, v in (logs or {}).items():
            cols[f"hl/{k}"] = np.asarray(v)
        cols["schema"] = np.array(json.dumps(self.schema()))
        buf = io.BytesIO()
        np.savez_compressed(buf, **cols)
        path = Path(path)
        atomic_write_bytes(path, buf.getvalue())
        return path


def load(path) -> tuple[dict, dict]:
    """(columns, schema) of a dump written by TrajectoryRecorder.save."""
    with np.load(path, allow_pickle=False) as f:
        cols = {k: f[k] for k in f.files if k != "schema"}
        schema = json.loads(str(f["schema"]))
    return cols, schema
