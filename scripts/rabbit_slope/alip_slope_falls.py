"""The ALIP planner on a planar robot's slopes, with the base height held above the stance contact
(`contact`, the default gait) or above the ground under the base (`follow`,
GaitConfig.height_follows_slope): per slope and command v_x, how many of 4 worlds (seed 0, the C
low level) fall within 9 s, and the mean walked v_x over the last 4.5 s of those that do not.

    OMP_NUM_THREADS=1 python scripts/rabbit_slope/alip_slope_falls.py {rabbit,walker2d} {contact,follow}

`... {contact,follow} trace <v_x> <slope>`: one world (the Python reference FL) step by step until
it falls: time, stance leg, phase, torso pitch [rad], swing-foot scuffs so far and the ticks of
the HL step at a torque limit.
"""

import sys

import numpy as np

from envs import make_env
from tsl_rl.planners import alip_planner_for

SLOPES = (-20, -15, -10, -5, 5, 10, 15, 20)  # deg
SPEEDS = (-1.0, -0.5, 0.5, 1.0)  # m/s


def main(robot: str, mode: str) -> None:
    if mode not in ("contact", "follow"):
        raise SystemExit(f"mode must be 'contact' or 'follow', got {mode!r}")
    for slope in SLOPES:
        row = []
        for vx in SPEEDS:
            env = make_env(robot, num_worlds=4, low_level="fast", speed_range=(vx, vx), speed_resample_prob=0.0,
                           slope_range_deg=(slope, slope), gait={"height_follows_slope": mode == "follow"})
            planner = alip_planner_for(env)
            env.set_seed(0)
            td, fell, vs = env.reset(), np.zeros(4, bool), []
            for t in range(300):
                td = env.step(planner(td))["next"]
                fell |= td["terminated"].numpy().reshape(-1)
                if t >= 150:
                    vs.append(np.asarray(env.info["v_avg"])[:, 0].copy())
                if fell.all():
                    break
            walked = f"{np.mean(np.mean(vs, 0)[~fell]):+.2f}" if vs and (~fell).any() else "-"
            row.append(f"{int(fell.sum())} ({walked})")
        print(f"| {robot} {mode} | {slope:+d} | " + " | ".join(row) + " |", flush=True)


def trace(robot: str, mode: str, vx: float, slope: float) -> None:
    env = make_env(robot, num_worlds=1, low_level="reference", speed_range=(vx, vx), speed_resample_prob=0.0,
                   slope_range_deg=(slope, slope), gait={"height_follows_slope": mode == "follow"})
    planner, w, g = alip_planner_for(env), env.worlds[0], None
    env.set_seed(0)
    td = env.reset()
    for _ in range(300):
        td = env.step(planner(td))["next"]
        g = env.gaits[0]
        print(f"t {w.d.time:4.2f} s  stance {g.stance}  phase {g.phase:.2f}  pitch {w.torso_pitch():+.3f}  "
              f"scuffs {g.n_scuffs}  saturated ticks {int(np.asarray(env.info['saturated'])[0, 0])}")
        if bool(td["terminated"].any()):
            print("fell")
            break


if __name__ == "__main__":
    if len(sys.argv) == 6 and sys.argv[3] == "trace":
        trace(sys.argv[1], sys.argv[2], float(sys.argv[4]), float(sys.argv[5]))
    elif len(sys.argv) == 3:
        main(sys.argv[1], sys.argv[2])
    else:
        raise SystemExit("usage: alip_slope_falls.py {rabbit,walker2d} {contact,follow} [trace <v_x> <slope>]")
