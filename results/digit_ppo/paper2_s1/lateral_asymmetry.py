"""ALIP planner + compiled TSID on a slope: walk (0.5, 0) m/s for 3 s, then (0.5, v_y) to 9 s, four
worlds from seed 0; prints how many fall and each world's mean walked v_y over the last 4.5 s
(a fallen world's value is meaningless). The probe behind results/digit_ppo/README.md's
"one-sided lateral loss" note:

    OMP_NUM_THREADS=1 python results/digit_ppo/paper2_s1/lateral_asymmetry.py 0.5 10
    OMP_NUM_THREADS=1 python results/digit_ppo/paper2_s1/lateral_asymmetry.py -0.5 10
"""

import sys

import numpy as np

from envs import make_env
from tsl_rl.planners import alip3d_planner_for

vy, slope = float(sys.argv[1]), float(sys.argv[2])
env = make_env("digit", num_worlds=4, speed_profile=((0.0, 0.5, 0.0), (3.0, 0.5, vy)), slope_range_deg=(slope, slope))
planner = alip3d_planner_for(env)
env.set_seed(0)
td = env.reset()
fell = np.zeros(4, bool)
vys = []
for t in range(300):
    td = env.step(planner(td))["next"]
    fell |= td["terminated"].numpy().reshape(-1)
    if t >= 150:
        vys.append(env.info["v_avg"][:, 1].copy())
    if fell.all():
        break
print(f"v_y {vy:+.1f} m/s on {slope:+.0f} deg: {fell.sum()} of 4 fell; mean walked v_y over the last 4.5 s "
      f"{np.mean(vys, 0).round(2) if vys else None}")
