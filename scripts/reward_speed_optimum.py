"""Which walking speed does the task-space reward prefer? The paper's reward (envs.config.Reward:
w . [r_vx, r_vy, r_Lcom, r_a], r_vx = exp(-((v - v_d) / width)^2), r_Lcom = exp(-|L_CoM|^2) with
L_CoM in kg m^2/s) pays for small centroidal angular momentum, and L_CoM grows with walking speed.
This measures r_Lcom(v) along the ALIP planner's gaits (flat ground, constant commands, 2 worlds x
9 s, means over the last 4.5 s, seed 777) and prints, for each command v_d and speed-reward width,
the walked speed v that maximises w_vx r_vx(v) + w_Lcom r_Lcom(v) on that curve (r_vy and r_a
held at 1: lateral command 0, steady actions).

    OMP_NUM_THREADS=1 python scripts/reward_speed_optimum.py ROBOT [EXTRA_ENV_OVERRIDES_JSON]
    e.g. ... digit '{"upright_start": true, "gait": {"height_follows_slope": true}}'

A policy's own gait can carry other L_CoM at a speed; this is the optimum along the model-based
stack's gaits, which walk every commanded speed here.
"""

import json
import sys

import numpy as np

from envs import make_env, robot_traits
from tsl_rl.planners import alip3d_planner_for, alip_planner_for
from tsl_rl.rollout import rollout

SPEEDS = (0.0, 0.25, 0.5, 0.75, 1.0, 1.25)  # m/s, ALIP commands
COMMANDS = (0.25, 0.5, 0.75, 1.0)  # m/s, v_d whose reward optimum is printed
WIDTHS = (0.5, 1.0)  # m/s: this project's runs, the paper's


def main(robot: str, extra: dict) -> None:
    lateral = robot_traits(robot).lateral
    walked, r_l, weights = [], [], None
    for vx in SPEEDS:
        cmd = {"speed_profile": ((0.0, vx, 0.0),)} if lateral else {"speed_range": (vx, vx), "speed_resample_prob": 0.0}
        env = make_env(robot, num_worlds=2, slope_range_deg=(0.0, 0.0), **cmd, **extra)
        weights = np.asarray(env.cfg.reward.reward_weights, float)
        planner = alip3d_planner_for(env) if lateral else alip_planner_for(env)
        logs = rollout(env, planner, 300, seed=777, stop_on_done=False)
        fell = logs["terminated"][..., 0].any(0)
        if fell.any():
            print(f"ALIP at v_d {vx:+.2f}: {int(fell.sum())} of 2 worlds fall; the curve stops below it")
            break
        v, r = logs["info/v_avg"][150:, :, 0].mean(), logs["terms/r_Lcom"][150:].mean()
        walked.append(v)
        r_l.append(r)
        print(f"ALIP at v_d {vx:+.2f}: walks {v:+.2f} m/s, r_Lcom {r:.3f}", flush=True)
    v = np.linspace(0.0, walked[-1], 2001)
    r = np.interp(v, walked, r_l)
    print(f"weights (r_vx, r_vy, r_Lcom, r_a) = {tuple(float(x) for x in weights)}")
    for vd in COMMANDS:
        if vd > walked[-1] + 0.02:  # beyond the measured curve
            continue
        best = [v[np.argmax(weights[0] * np.exp(-((v - vd) / w) ** 2) + weights[2] * r)] for w in WIDTHS]
        print(f"v_d {vd:.2f}: reward-optimal walked speed " + ", ".join(
            f"{b:.2f} (width {w})" for b, w in zip(best, WIDTHS, strict=True)))


if __name__ == "__main__":
    if len(sys.argv) not in (2, 3):
        raise SystemExit(__doc__)
    main(sys.argv[1], json.loads(sys.argv[2]) if len(sys.argv) == 3 else {})
