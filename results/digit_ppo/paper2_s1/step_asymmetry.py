"""Step-to-step states of ALIP + compiled TSID on a slope: one world from seed 0 at (0.5, 0) m/s;
for the last 8 steps, the stance leg, the last HL action of the step (mirrored left-stance frame:
p_sw_x, p_sw_y relative to the CoM [m], pitch, dh) and the observation then (x, y [m], L_x, L_y
[kg m^2/s], e_vx, e_vy [m/s]). A symmetric gait repeats every step; a limp alternates:

    OMP_NUM_THREADS=1 python results/digit_ppo/paper2_s1/step_asymmetry.py 10
"""

import sys

from envs import make_env
from tsl_rl.planners import alip3d_planner_for

slope = float(sys.argv[1])
env = make_env("digit", num_worlds=1, speed_profile=((0.0, 0.5, 0.0),), slope_range_deg=(slope, slope))
planner = alip3d_planner_for(env)
env.set_seed(0)
td = env.reset()
prev, last, rows = int(env.stance[0]), None, []
for _ in range(200):
    td = planner(td)
    step = (td["action"][0].numpy().copy(), td["observation"][0].numpy().copy())
    td = env.step(td)["next"]
    if int(env.stance[0]) != prev:  # the step of stance `prev` ended: its last action and state
        rows.append(f"{'LR'[prev]} stance: action {last[0].round(3)}, observation {last[1][:6].round(3)}")
        prev = int(env.stance[0])
    last = step
print(f"{slope:+.0f} deg:")
print("\n".join(rows[-8:]))
