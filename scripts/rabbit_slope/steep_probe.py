"""A trained planar HL policy on one slope: per command v_x, how many of 3 worlds fall within 9 s,
the mean walked v_x of the others over the last 4.5 s, and how its actions sit in their bounds
(the fraction of HL steps within 2 % of the range from the low / high bound, per action entry:
swing x, torso pitch, height offset; swing y is fixed at 0 for planar robots).

    OMP_NUM_THREADS=1 python scripts/rabbit_slope/steep_probe.py CHECKPOINT SLOPE_DEG [SEED]

SEED (default 12345) seeds the worlds' initial states; never use the held-out 424242 / 31337.
"""

import sys

import numpy as np

from envs import EnvFactory
from tsl_rl.experiment import run_policy

SPEEDS = (-1.0, -0.5, 0.0, 0.5, 1.0)  # m/s
NAMES = {0: "swing x", 2: "pitch", 3: "dh"}


def main(checkpoint: str, slope: float, seed: int) -> None:
    if seed in (424242, 31337):
        raise SystemExit(f"seed {seed} is held out for final evaluations; pick another")
    for vx in SPEEDS:
        logs, env, _ = run_policy(checkpoint, "", 3, seed, env_factory=EnvFactory, speed_range=(vx, vx),
                                  speed_resample_prob=0.0, slope_range_deg=(slope, slope))
        term = logs["terminated"][..., 0]  # (T, N)
        fell = term.any(0)
        T = term.shape[0]
        v = logs["info/v_avg"][T // 2:, :, 0]
        walked = f"{v[:, ~fell].mean():+.2f}" if (~fell).any() else "-"
        a, low, high = logs["action"], env.low, env.high
        alive = ~np.maximum.accumulate(term, axis=0)  # steps before each world's fall
        tol = 0.02 * (high - low)
        parts = []
        for k, name in NAMES.items():
            x = a[..., k][alive]
            parts.append(f"{name} mean {x.mean():+.3f} low {np.mean(x <= low[k] + tol[k]):.0%} "
                         f"high {np.mean(x >= high[k] - tol[k]):.0%}")
        print(f"slope {slope:+.0f} v_d {vx:+.1f}: fell {int(fell.sum())}/3, walked {walked} m/s | " + " | ".join(parts),
              flush=True)


if __name__ == "__main__":
    if len(sys.argv) not in (3, 4):
        raise SystemExit(__doc__)
    main(sys.argv[1], float(sys.argv[2]), int(sys.argv[3]) if len(sys.argv) == 4 else 12345)
