"""Friction use under each stance foot of ALIP + TSID on a slope: one world from seed 0 at
(0.5, 0) m/s for 180 HL steps; at every tick from HL step 60 on where a foot's normal force is
above 50 N, |f_t| / f_n of its summed contact force. The per-tick hook makes the env run its
Python tick loop (the Python TSID):

    OMP_NUM_THREADS=1 python results/digit_ppo/paper2_s1/contact_friction.py 10
"""

import sys

import mujoco
import numpy as np

from envs import make_env
from tsl_rl.planners import alip3d_planner_for

slope = float(sys.argv[1])
env = make_env("digit", num_worlds=1, speed_profile=((0.0, 0.5, 0.0),), slope_range_deg=(slope, slope))
planner = alip3d_planner_for(env)
env.set_seed(0)
td = env.reset()
w = env.worlds[0]
ratio, normal = {0: [], 1: []}, {0: [], 1: []}
f6 = np.zeros(6)


def hook(d):
    if env.episode_step[0] < 60:
        return
    for leg in (0, 1):
        total = np.zeros(3)
        for i in range(d.ncon):
            c = d.contact[i]
            if w.foot_geom[leg] in (c.geom1, c.geom2) and w.floor_geom in (c.geom1, c.geom2):
                mujoco.mj_contactForce(w.m, d, i, f6)
                total += f6[:3]
        if total[0] > 50.0:
            ratio[leg].append(np.hypot(total[1], total[2]) / total[0])
            normal[leg].append(total[0])


w.on_step = hook
for _ in range(180):
    td = env.step(planner(td))["next"]
for leg in (0, 1):
    u = np.array(ratio[leg])
    print(f"{'LR'[leg]} foot: {len(u)} ticks, |f_t| / f_n mean {u.mean():.3f}, 95th percentile "
          f"{np.percentile(u, 95):.3f}, mean f_n {np.mean(normal[leg]):.0f} N")
