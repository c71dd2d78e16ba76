"""What a Digit HL checkpoint walks at constant commands: flat ground, 2 worlds x 9 s per command
(v_x, v_y), the mean v_avg over the last 4.5 s of the worlds that do not fall, and its reward terms
there. A diagnostic on a seed that is not held out (default 777), not an acceptance evaluation.

    OMP_NUM_THREADS=1 python scripts/digit_ppo/walked_speeds.py CHECKPOINT [CHECKPOINT ...] [--seed S]

Several checkpoints print one table each, for side-by-side comparisons (e.g. a run and a branch of
it at the same iteration).
"""

import argparse

import numpy as np

from envs import EnvFactory
from tsl_rl.experiment import run_policy

COMMANDS = ((-1.0, 0.0), (-0.5, 0.0), (0.0, 0.0), (0.5, 0.0), (1.0, 0.0), (1.5, 0.0), (0.5, 0.5), (0.5, -0.5))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("checkpoints", nargs="+")
    p.add_argument("--seed", type=int, default=777)
    a = p.parse_args()
    if a.seed in (424242, 31337):
        raise SystemExit(f"seed {a.seed} is held out for final evaluations; pick another")
    for ck in a.checkpoints:
        print(f"{ck} (seed {a.seed}):")
        errs = []
        for vx, vy in COMMANDS:
            logs, _, _ = run_policy(ck, "", 2, a.seed, env_factory=EnvFactory, speed_profile=((0.0, vx, vy),),
                                    slope_range_deg=(0.0, 0.0), slope_flat_prob=0.0)
            fell = logs["terminated"][..., 0].any(0)
            if fell.all():
                print(f"  v_d ({vx:+.1f}, {vy:+.1f}): both worlds fall", flush=True)
                continue
            v = logs["info/v_avg"][150:][:, ~fell]
            terms = {k: logs[f"terms/{k}"][150:][:, ~fell].mean() for k in ("r_vx", "r_vy", "r_Lcom", "r_a")}
            errs.append(abs(v[..., 0].mean() - vx))
            print(f"  v_d ({vx:+.1f}, {vy:+.1f}): walks ({v[..., 0].mean():+.2f}, {v[..., 1].mean():+.2f})"
                  f"{', 1 of 2 falls' if fell.any() else ''}; " + " ".join(f"{k} {x:.3f}" for k, x in terms.items()),
                  flush=True)
        print(f"  mean |walked v_x - v_x^d| over the commands walked: {np.mean(errs):.3f} m/s")


if __name__ == "__main__":
    main()
