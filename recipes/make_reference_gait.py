"""Record the end-to-end baseline's reference gait: one cycle of the ALIP planner + LL walking.

    python recipes/make_reference_gait.py --robot rabbit      # 0.8 m/s (the paper's Digit speed)
    python recipes/make_reference_gait.py --robot walker2d    # 0.5 m/s (the planner's top tested speed)
    python recipes/make_reference_gait.py --robot digit       # 0.8 m/s forward (the paper's reference)
    python recipes/make_reference_gait.py --robot digit --speeds -0.5 -0.3 0 0.25 0.5 0.8
                                      # one cycle per command: envs/robots/digit/reference_gaits/v<speed>.csv

One world starts from the nominal stand pose without noise and walks `seconds` at the command
under the Python reference low level (1 kHz; Digit: the 3D ALIP planner + TSID); every tick's
qpos and qvel are recorded. The last complete cycle (touchdown onto the left leg to the next
one, two steps) is resampled linearly to `samples` phases and written to
envs/robots/<robot>/reference_gait.csv (or --out); base x is made relative to the cycle start
(Digit: base y relative to its mean over the cycle, the quaternion renormalised after the
resampling). The run is deterministic: rerunning it rewrites the same bytes
(tests/test_end_to_end.py checks this).
"""

import copy
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import tyro

from envs import ROBOT_TRAITS, make_env
from envs.low_level import low_level, per_tick_low_level
from envs.reference_gait import reference_path, write_reference
from tsl_rl.io import atomic_write_text
from tsl_rl.planners import alip_planner_for


@dataclass
class Config:
    """Reference gait recording."""

    robot: str = "rabbit"  # a registered robot: rabbit | walker2d | digit
    speed: float = 0.0  # m/s; 0 takes the robot's default (RobotTraits.reference_gait_speed)
    # m/s: record one cycle per commanded speed (0 included) to envs/robots/<robot>/reference_gaits/
    # (the end-to-end configs' reference_speeds) instead of the single reference; --out is then ignored
    speeds: tuple[float, ...] = ()
    seconds: float = 6.0  # walking time; the last full cycle is kept
    samples: int = 200  # phases per cycle
    out: Path | None = None  # default: envs/robots/<robot>/reference_gait.csv


def record(robot: str, speed: float, seconds: float, samples: int) -> str:
    """CSV text of the reference (see envs/reference_gait.py)."""
    if robot not in ROBOT_TRAITS:  # a registered robot's traits (a robot registered at run time included)
        raise ValueError(f"unknown robot {robot!r} for a reference gait; expected one of {sorted(ROBOT_TRAITS)}")
    if not samples >= 10:
        raise ValueError(f"samples must be >= 10, got {samples}")
    settings = copy.deepcopy(ROBOT_TRAITS[robot].reference_recording)
    if "low_level" in settings and low_level(settings["low_level"]).compiled:  # its ticks never reach on_step
        raise ValueError(f"{robot}: reference_recording's low_level {settings['low_level']!r} is a compiled loop "
                         f"with no per-tick hook; expected a per-tick one such as "
                         f"{per_tick_low_level(settings['low_level'])!r}")
    # flat ground, a constant command, no initial joint velocities, plus the robot's own recording
    # settings (envs.RobotTraits.reference_recording: its per-tick low level, no start noise)
    env = make_env(robot, num_worlds=1, speed_profile=((0.0, speed),), slope_range_deg=(0.0, 0.0),
                   init_qvel_std=0.0, **settings)
    planner = alip_planner_for(env)  # planar or 3D, from the env's alip_parameters()
    env.set_seed(0)
    td = env.reset()
    world = env.worlds[0]
    ts, qs, vs, st = [], [], [], []

    def tick(d):
        ts.append(d.time)
        qs.append(d.qpos.copy())
        vs.append(d.qvel.copy())
        st.append(int(env.stance[0]))

    world.on_step = tick
    for _ in range(int(round(seconds / env.dt_hl))):
        td = env.step(planner(td))["next"]
        if bool(td["done"].any()):
            raise RuntimeError(f"{robot} fell at t = {ts[-1]:.2f} s while recording the reference at {speed} m/s")
    world.on_step = None
    t, q, v, st = np.array(ts), np.array(qs), np.array(vs), np.array(st)
    # touchdowns onto the left leg (stance 1 -> 0): the last two bound the kept cycle
    starts = np.flatnonzero((st[1:] == 0) & (st[:-1] == 1)) + 1
    if len(starts) < 2:
        raise RuntimeError(f"{robot}: fewer than two left touchdowns in {seconds} s; record longer")
    a, b = starts[-2], starts[-1]
    duration = float(t[b] - t[a])
    phase_t = t[a] + np.arange(samples) / samples * duration
    qpos = np.stack([np.interp(phase_t, t[a:b + 1], q[a:b + 1, j]) for j in range(q.shape[1])], axis=1)
    qvel = np.stack([np.interp(phase_t, t[a:b + 1], v[a:b + 1, j]) for j in range(v.shape[1])], axis=1)
    x0 = q[a, 0]
    qpos[:, 0] -= x0
    measured = float((q[b, 0] - x0) / duration)
    qpos_names, qvel_names = _coordinate_names(env.model)
    if env.model.jnt_type[0] == int(mujoco.mjtJoint.mjJNT_FREE):  # a floating base (3D): y, quaternion
        qpos[:, 1] -= qpos[:, 1].mean()
        qpos[:, 3:7] /= np.linalg.norm(qpos[:, 3:7], axis=1, keepdims=True)
    return write_reference(robot, speed, measured, duration, qpos, qvel, qpos_names, qvel_names)


def _coordinate_names(m: mujoco.MjModel) -> tuple[list[str], list[str]]:
    """Names of the qpos and qvel entries: a hinge or slide joint's name; a free joint's
    x y z qw qx qy qz and vx vy vz wx wy wz after its name."""
    qn, vn = [], []
    for j in range(m.njnt):
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
        if m.jnt_type[j] == int(mujoco.mjtJoint.mjJNT_FREE):
            qn += [f"{name}_{c}" for c in ("x", "y", "z", "qw", "qx", "qy", "qz")]
            vn += [f"{name}_{c}" for c in ("vx", "vy", "vz", "wx", "wy", "wz")]
        elif m.jnt_type[j] in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):
            qn.append(name)
            vn.append(name)
        else:
            raise ValueError(f"joint {name!r}: reference gaits support free, hinge and slide joints")
    return qn, vn


def main(cfg: Config) -> Path:
    """Record and write the reference(s); returns the (last) file written."""
    if cfg.speeds:
        jobs = [(v, reference_path(cfg.robot, v)) for v in cfg.speeds]
    else:
        default = ROBOT_TRAITS[cfg.robot].reference_gait_speed if cfg.robot in ROBOT_TRAITS else 0.0
        jobs = [(cfg.speed or default, cfg.out or reference_path(cfg.robot))]
    for speed, out in jobs:
        text = record(cfg.robot, speed, cfg.seconds, cfg.samples)
        out.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(out, text)
        meta = dict(line[2:].split("=", 1) for line in text.splitlines() if line.startswith("# "))
        print(f"{cfg.robot}: cycle {float(meta['cycle_duration']):.3f} s, {float(meta['speed']):.3f} m/s "
              f"(command {meta['speed_command']}) -> {out}")
    return out


if __name__ == "__main__":
    main(tyro.cli(Config, description=__doc__))
