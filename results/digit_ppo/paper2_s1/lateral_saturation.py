"""Per-actuator torque saturation of ALIP + the Python TSID on a slope, on
lateral_asymmetry.py's schedule ((0.5, 0) m/s for 3 s, then (0.5, v_y)), 2 worlds from seed 0, for
170 HL steps (5.1 s); prints the fraction of ticks from 3 s on at >= 99 % of each motor's limit
(those above 0.5 %) and the mean |tau| / limit (those above 0.3):

    OMP_NUM_THREADS=1 python results/digit_ppo/paper2_s1/lateral_saturation.py 0.5 10
"""

import sys

import numpy as np

from envs import make_env
from envs.trajectory import TrajectoryRecorder
from tsl_rl.planners import alip3d_planner_for

vy, slope = float(sys.argv[1]), float(sys.argv[2])
env = make_env("digit", num_worlds=2, speed_profile=((0.0, 0.5, 0.0), (3.0, 0.5, vy)),
               slope_range_deg=(slope, slope), low_level="python")
planner = alip3d_planner_for(env)
env.set_seed(0)
rec = TrajectoryRecorder(env)
td = env.reset()
fell = np.zeros(2, bool)
steps = 0
while steps < 170 and not fell.all():
    td = env.step(planner(td))["next"]
    fell |= td["terminated"].numpy().reshape(-1)
    steps += 1
a = rec.arrays()
tau, lim = a["tick/tau"], env.model.actuator_ctrlrange[:, 1]
late = a["tick/hl_step"] >= 100
names = [env.model.actuator(k).name for k in range(env.model.nu)]
sat = (np.abs(tau[late]) >= 0.99 * lim).mean(0)
load = (np.abs(tau[late]) / lim).mean(0)
print(f"v_y {vy:+.1f} m/s on {slope:+.0f} deg: {fell.sum()} of 2 fell in {steps} HL steps; "
      f"fallback ticks {a['tick/fallback'][late].mean():.3f}")
print("  saturated:", {n: round(float(s), 3) for n, s in zip(names, sat, strict=True) if s > 0.005})
print("  mean |tau| / limit:", {n: round(float(x), 2) for n, x in zip(names, load, strict=True) if x > 0.3})
