"""Stance-foot slip of ALIP + compiled TSID on a slope, one world from seed 0, on
lateral_asymmetry.py's schedule ((0.5, 0) m/s for 3 s, then (0.5, v_y)): at each stance change,
the old stance foot's yaw change over its stance [deg] and how far its body origin moved in the
horizontal plane [mm] (the last 12 stances):

    OMP_NUM_THREADS=1 python results/digit_ppo/paper2_s1/stance_slip.py 0.0 10
"""

import sys

import numpy as np

from envs import make_env
from tsl_rl.planners import alip3d_planner_for

vy, slope = float(sys.argv[1]), float(sys.argv[2])
env = make_env("digit", num_worlds=1, speed_profile=((0.0, 0.5, 0.0), (3.0, 0.5, vy)), slope_range_deg=(slope, slope))
planner = alip3d_planner_for(env)
env.set_seed(0)
td = env.reset()
w = env.worlds[0]
feet = [w.m.body(n).id for n in ("toe_roll_l", "toe_roll_r")]


def yaw(body: int) -> float:
    R = w.d.xmat[body].reshape(3, 3)
    return float(np.degrees(np.arctan2(R[1, 0], R[0, 0])))


prev = int(env.stance[0])
start, pos0, rows = yaw(feet[prev]), w.d.xpos[feet[prev]].copy(), []
for t in range(200):
    td = env.step(planner(td))["next"]
    st = int(env.stance[0])
    if st != prev:  # the old stance foot lifts off
        slide = float(np.linalg.norm(w.d.xpos[feet[prev]][:2] - pos0[:2])) * 1000
        rows.append(f"t {0.03 * (t + 1):.2f} s, {'LR'[prev]} stance: yaw {yaw(feet[prev]) - start:+.2f} deg, "
                    f"slide {slide:.1f} mm")
        prev, start, pos0 = st, yaw(feet[st]), w.d.xpos[feet[st]].copy()
    if bool(td["terminated"][0]):
        break
print(f"v_y {vy:+.1f} m/s from 3 s on {slope:+.0f} deg:")
print("\n".join(rows[-12:]))
