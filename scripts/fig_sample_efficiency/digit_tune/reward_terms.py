"""Which reward terms an end-to-end checkpoint earns against its setting's zero residual (the
reference gait replayed on the setting's servos): constant commands, flat, 9 s, 5 worlds (seed
900001, the periodic-evaluation seed), each term's mean from 1.5 s on and the weighted reward.

    python scripts/fig_sample_efficiency/digit_tune/reward_terms.py CHECKPOINT SETTING [V ...]   (default -0.5 0.5 1.0)
"""

import sys
from pathlib import Path

import numpy as np
from constant_commands import actor, replay

SETTLE = 50  # HL steps (1.5 s) left out after the start


def main(ck: str, setting: str, speeds: list[float]) -> None:
    if not Path(ck).is_file():
        raise SystemExit(f"checkpoint {ck!r} not found; expected a .pt file (e.g. best_actor.pt)")
    for v in speeds:
        ref, core = replay(setting, v)
        pol = actor(ck, v)
        means = {name: np.stack([logs[f"terms/{k}"][..., 0] for k in core.REWARD_TERMS], -1)[SETTLE:].mean((0, 1))
                 .astype(np.float64) for name, logs in (("replay", ref), ("actor", pol))}
        w = np.asarray(core.weights)
        print(f"v_d {v}: weights ({' '.join(core.REWARD_TERMS)}) {np.round(w, 3).tolist()}; speed_reward_scale "
              f"{core.cfg.reward.speed_reward_scale}; " + "; ".join(
                  f"{name} {np.round(m, 3).tolist()} reward {m @ w:.3f}" for name, m in means.items()), flush=True)


if __name__ == "__main__":
    if len(sys.argv) < 3:
        raise SystemExit(__doc__)
    main(sys.argv[1], sys.argv[2], [float(v) for v in sys.argv[3:]] or [-0.5, 0.5, 1.0])
