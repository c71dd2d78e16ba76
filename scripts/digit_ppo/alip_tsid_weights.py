"""The ALIP planner's 9 s walks (2 worlds, compiled TSID, seed 0) at the test commands and on +-10
deg with the TSID's height weight w_height = W: falls, walked (v_x, v_y) over the last 5 s and
TSID fallbacks per condition:

    python scripts/digit_ppo/alip_tsid_weights.py W      (about 1 min)
"""

import sys

import numpy as np

import envs
from tsl_rl.planners import alip3d_planner_for
from tsl_rl.rollout import rollout

CONDITIONS = [(0.5, 0.0, 0.0), (0.8, 0.0, 0.0), (0.0, 0.3, 0.0), (-0.3, 0.0, 0.0), (1.5, 0.0, 0.0),
              (0.5, 0.0, 10.0), (0.5, 0.0, -10.0)]  # (v_x, v_y m/s, slope deg)


def main():
    w_height = float(sys.argv[1])
    for vx, vy, slope in CONDITIONS:
        env = envs.make_env("digit", num_worlds=2, speed_profile=((0.0, vx, vy),), slope_range_deg=(slope, slope),
                            tsid={"w_height": w_height})
        logs = rollout(env, alip3d_planner_for(env), 300, seed=0)  # ends at the first fall
        fell, walked = bool(logs["terminated"].any()), "-"
        if not fell:
            b, k = logs["info/base_pos"].astype(float), int(round(5.0 / env.dt_hl))
            walked = np.round((b[-1, :, :2] - b[-1 - k, :, :2]) / (k * env.dt_hl), 3).tolist()
        print(f"w_height {w_height} cmd ({vx},{vy}) slope {slope}: fell {fell}, v last 5 s {walked}, "
              f"fallbacks {int(logs['info/ll_fallback_episode'][-1].max())}")


if __name__ == "__main__":
    main()
