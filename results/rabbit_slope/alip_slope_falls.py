"""The ALIP planner on a planar robot's slopes, with the base height held above the stance contact
(`contact`, the default gait) or above the ground under the base (`follow`,
GaitConfig.height_follows_slope): per slope and command v_x, how many of 4 worlds (seed 0, the C
low level) fall within 9 s, and the mean walked v_x over the last 4.5 s of those that do not.

    OMP_NUM_THREADS=1 python results/rabbit_slope/alip_slope_falls.py {rabbit,walker2d} {contact,follow}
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


if __name__ == "__main__":
    if len(sys.argv) != 3:
        raise SystemExit("usage: alip_slope_falls.py {rabbit,walker2d} {contact,follow}")
    main(sys.argv[1], sys.argv[2])
