"""Does a residual setting's zero action (the reference gait replayed on its servos) survive the
periodic evaluation's SWEEP? 5 worlds, seed 900001, flat, 9 s: the HL step of each fall and the
mean v_avg per SWEEP stair, for each reference_speed_rate given (m/s^2; 0 = the reference follows
the command at once).

    python scripts/fig_sample_efficiency/digit_tune/replay_sweep.py SETTING [RATE ...]   (default 0 0.5)
"""

import sys
from pathlib import Path

import numpy as np

import envs
from envs.scenarios import SWEEP

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "recipes"))
import fig_sample_efficiency  # noqa: E402


def main(setting: str, rates: list[float]) -> None:
    if setting not in fig_sample_efficiency.SETTINGS:
        raise SystemExit(f"unknown setting {setting!r}; expected one of {sorted(fig_sample_efficiency.SETTINGS)}")
    kw, _ = fig_sample_efficiency._e2e_overrides("digit", setting)
    if not kw.get("action_residual"):
        raise SystemExit(f"setting {setting!r} is not a residual one: its zero action is no replay")
    profile = tuple((t, v, 0.0) for t, v in SWEEP)
    steps = 300
    for rate in rates:
        core = envs.make_core("digit_e2e", num_worlds=5, speed_profile=profile, episode_steps=steps,
                              **{**kw, "slope_range_deg": (0.0, 0.0), "reference_speed_rate": rate})
        core.seed_np(900_001)
        core.reset_np()
        fell, v = np.full(5, -1), []
        for t in range(steps):
            _, _, term, _, info = core.step_np(np.zeros((5, core.low.size)))
            fell[np.asarray(term, dtype=bool).reshape(-1) & (fell < 0)] = t
            v.append(info["v_avg"][:, 0].copy())
        v = np.array(v)
        print(f"{setting} reference_speed_rate {rate}: falls {int((fell >= 0).sum())}/5 at HL step {fell.tolist()} "
              f"(-1: none)")
        for k, (t0, vd) in enumerate(SWEEP):
            a, b = round(t0 / core.dt_hl), round(SWEEP[k + 1][0] / core.dt_hl) if k + 1 < len(SWEEP) else steps
            print(f"  v_d {vd:+.1f} ({t0:.1f} s on): mean v_avg {np.round(v[a:b].mean(0), 2).tolist()}", flush=True)


if __name__ == "__main__":
    if len(sys.argv) < 2:
        raise SystemExit(__doc__)
    main(sys.argv[1], [float(r) for r in sys.argv[2:]] or [0.0, 0.5])
