"""Does a residual setting's zero action (the reference gait replayed on its servos) survive the
periodic evaluation's SWEEP? 5 worlds, seed 900001, flat, 9 s: the HL step of each fall and the
mean v_avg per SWEEP stair, for each reference_speed_rate given (m/s^2; 0 = the reference follows
the command at once).

    python scripts/fig_sample_efficiency/digit_tune/replay_sweep.py SETTING [RATE ...]   (default 0 0.5)
"""

import sys

import numpy as np
from constant_commands import replay_profile

from envs.scenarios import SWEEP


def main(setting: str, rates: list[float]) -> None:
    profile = tuple((t, v, 0.0) for t, v in SWEEP)
    for rate in rates:
        try:
            logs, core = replay_profile(setting, profile, reference_speed_rate=rate)
        except ValueError as e:  # an unknown or non-residual setting
            raise SystemExit(str(e)) from None
        term, v = logs["terminated"][..., 0], logs["info/v_avg"][..., 0]
        fell = np.where(term.any(0), term.argmax(0), -1)
        print(f"{setting} reference_speed_rate {rate}: falls {int((fell >= 0).sum())}/5 at HL step {fell.tolist()} "
              f"(-1: none)")
        for k, (t0, vd) in enumerate(SWEEP):
            a, b = round(t0 / core.dt_hl), round(SWEEP[k + 1][0] / core.dt_hl) if k + 1 < len(SWEEP) else len(v)
            print(f"  v_d {vd:+.1f} ({t0:.1f} s on): mean v_avg {np.round(v[a:b].mean(0), 2).tolist()}", flush=True)


if __name__ == "__main__":
    if len(sys.argv) < 2:
        raise SystemExit(__doc__)
    main(sys.argv[1], [float(r) for r in sys.argv[2:]] or [0.0, 0.5])
