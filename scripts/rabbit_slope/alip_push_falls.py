"""The ALIP planner (the model-based foot placement, no learning) under the push grid's forces on
flat ground: per force and duration, how many of WORLDS worlds (seed 0, the C low level) fall
within 3 s after the push ends, and when. The push starts at the first touchdown after 2 s, at the
held command v_d (default 0.5 m/s, the push grid's). It tells which pushes the low level and a
foot-placement law can survive at all, against which the HL policy's push survival reads.

    OMP_NUM_THREADS=1 python scripts/rabbit_slope/alip_push_falls.py {rabbit,walker2d} [V_D]

`... {rabbit,walker2d} trace <F> <duration> [V_D] [TORQUE_SCALE]`: one world (the Python
reference FL, its torque limits times TORQUE_SCALE, default 1) per HL step from 0.5 s before the
push until it falls: time, stance leg, gait phase, torso pitch [rad],
base height above the stance contact [m], CoM x ahead of the stance contact [m], walked v_avg
[m/s], the planner's swing-foot x [m] and the ticks of the HL step at a torque limit.
"""

import sys

import numpy as np

from envs import make_env
from tsl_rl.planners import alip_planner_for
from tsl_rl.rollout import PushAtPhase

FORCES = (-80.0, -60.0, -40.0, -20.0, 20.0, 40.0, 60.0)  # N, the push grid's without its 0 N column
DURATIONS = (0.15, 0.5, 1.0, 2.0, 3.0)  # s
WORLDS = 2
WARMUP_S, SURVIVE_S = 2.0, 3.0


def main(robot: str, vx: float) -> None:
    forces = np.repeat(FORCES, WORLDS)
    n = len(forces)
    print(f"{robot}, ALIP planner + C low level, v_d {vx} m/s, flat; per cell: worlds fallen of {WORLDS} "
          f"(seconds from the push start to the fall)")
    print("| F [N] | " + " | ".join(f"{d} s" for d in DURATIONS) + " |")
    cells = {}
    for d in DURATIONS:
        env = make_env(robot, num_worlds=n, low_level="fast", speed_range=(vx, vx), speed_resample_prob=0.0)
        planner = alip_planner_for(env)
        push = PushAtPhase(env, forces, d, 0.0, WARMUP_S)
        steps = int(np.ceil((WARMUP_S + 3 * env.cfg.gait.step_duration + d + SURVIVE_S) / env.dt_hl)) + 1
        env.set_seed(0)
        td, fell_at = env.reset(), np.full(n, np.nan)
        for k in range(steps):
            push(k, td)
            td = env.step(planner(td))["next"]
            term = td["terminated"].numpy().reshape(-1)
            t = (k + 1) * env.dt_hl
            judged = t <= push.start_s + d + SURVIVE_S + 1e-9  # nan start: not yet pushed, not judged
            fell_at[np.isnan(fell_at) & term & judged] = t
        for j, f in enumerate(FORCES):
            sel = slice(j * WORLDS, (j + 1) * WORLDS)
            late = fell_at[sel] - push.start_s[sel]
            cells[f, d] = f"{int(np.isfinite(late).sum())}" + (
                f" ({', '.join(f'{x:.2f}' for x in late[np.isfinite(late)])})" if np.isfinite(late).any() else "")
    for f in FORCES:
        print(f"| {f:+.0f} | " + " | ".join(cells[f, d] for d in DURATIONS) + " |", flush=True)
    pushed = sum(int(c.split()[0]) for c in cells.values())
    print(f"survived {1 - pushed / (len(FORCES) * len(DURATIONS) * WORLDS):.1%} of the pushed worlds")


def scale_limits(env, scale: float) -> None:
    """Multiply the torque limits of a TaskSpaceEnv on the reference low level by `scale`: the FL's
    clip and MuJoCo's ctrlrange."""
    if not scale > 0:
        raise ValueError(f"torque scale must be > 0, got {scale}")
    for model in {id(w.m): w.m for w in env.worlds}.values():
        model.actuator_ctrlrange[:] *= scale
    env._controller.limit = env._controller.limit * scale


def trace(robot: str, force: float, duration: float, vx: float, torque_scale: float = 1.0) -> None:
    env = make_env(robot, num_worlds=1, low_level="reference", speed_range=(vx, vx), speed_resample_prob=0.0)
    scale_limits(env, torque_scale)
    planner, w = alip_planner_for(env), env.worlds[0]
    push = PushAtPhase(env, [force], duration, 0.0, WARMUP_S)
    env.set_seed(0)
    td = env.reset()
    for k in range(int((WARMUP_S + 3 * env.cfg.gait.step_duration + duration + SURVIVE_S) / env.dt_hl) + 1):
        push(k, td)
        action = planner(td)
        td = env.step(action)["next"]
        g = env.gaits[0]
        if w.d.time >= np.nan_to_num(push.start_s[0], nan=np.inf) - 0.5:
            c, v = w.contact_point(g.stance), float(np.asarray(env.info["v_avg"])[0, 0])
            print(f"t {w.d.time - push.start_s[0]:+5.2f} s  stance {g.stance}  phase {g.phase:.2f}  "
                  f"pitch {w.torso_pitch():+.3f}  h {w.base_pos()[2] - c[2]:.3f}  com-x {w.com()[0] - c[0]:+.3f}  "
                  f"v_avg {v:+.2f}  swing x {float(action['action'][0, 0]):+.3f}  "
                  f"saturated ticks {int(np.asarray(env.info['saturated'])[0, 0])}")
        if bool(td["terminated"].any()):
            print("fell")
            break


if __name__ == "__main__":
    if len(sys.argv) in (5, 6, 7) and sys.argv[2] == "trace":
        trace(sys.argv[1], *map(float, sys.argv[3:5]), *map(float, sys.argv[5:]))
    elif len(sys.argv) in (2, 3):
        main(sys.argv[1], float(sys.argv[2]) if len(sys.argv) == 3 else 0.5)
    else:
        raise SystemExit(__doc__)
