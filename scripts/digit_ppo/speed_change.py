"""How fast does Digit change speed: the ALIP planner (its reference ramp accel_limit 0.5, 1, 2
m/s^2) against a trained HL policy, on the compiled TSID, flat ground, 2 worlds, the profile
v_x = 0 -> 1 m/s at t = 1 s -> 0 at t = 5 s (v_y = 0). Prints, per controller, the time from each
step until both worlds' v_avg (the env's 2T = 0.8 s window) passes 0.9 m/s going up and 0.1 m/s
going down, the peak v_avg and whether a world fell:

    python scripts/digit_ppo/speed_change.py [CHECKPOINT ...] [--seed S]

(about 1 min per controller). The policy runs deterministically under its checkpoint's training
env overrides (tsl_rl.experiment.run_policy).
"""

import argparse

import numpy as np

import envs
from tsl_rl.experiment import run_policy
from tsl_rl.planners import alip3d_planner_for
from tsl_rl.rollout import rollout

PROFILE = ((0.0, 0.0, 0.0), (1.0, 1.0, 0.0), (5.0, 0.0, 0.0))
STEPS = 300  # 9 s
ENV = dict(speed_profile=PROFILE, slope_range_deg=(0.0, 0.0), episode_steps=STEPS)


def times(v_avg: np.ndarray, terminated: np.ndarray, dt: float) -> str:
    """v_avg (T, N), terminated (T, N) -> the summary line's numbers."""
    t = (np.arange(len(v_avg)) + 1) * dt

    def first(cond, t0):
        i = np.flatnonzero(cond)
        return f"{t[i[0]] - t0:.2f} s" if len(i) else "never"

    up = first((t > 1.0) & (v_avg.min(1) >= 0.9), 1.0)
    down = first((t > 5.0) & (v_avg.max(1) <= 0.1), 5.0)
    return f"0 -> 0.9 m/s in {up}, 1 -> 0.1 m/s in {down}, peak {v_avg.max():.2f} m/s, fell {bool(terminated.any())}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("checkpoints", nargs="*")
    ap.add_argument("--seed", type=int, default=3)
    args = ap.parse_args()
    for accel in (0.5, 1.0, 2.0):
        env = envs.make_env("digit", num_worlds=2, **ENV)
        logs = rollout(env, alip3d_planner_for(env, accel_limit=accel), STEPS, seed=args.seed, stop_on_done=False)
        print(f"ALIP planner, accel_limit {accel} m/s^2: "
              + times(logs["info/v_avg"][:, :, 0], logs["terminated"][:, :, 0], env.dt_hl))
    for ck in args.checkpoints:
        logs, env, _ = run_policy(ck, "", 2, args.seed, env_factory=envs.EnvFactory, **ENV)
        print(f"policy {ck}: " + times(logs["info/v_avg"][:, :, 0], logs["terminated"][:, :, 0], env.dt_hl))


if __name__ == "__main__":
    main()
