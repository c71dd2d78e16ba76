"""Which reward terms an end-to-end checkpoint earns against its setting's zero residual (the
reference gait replayed on the setting's servos): constant commands, flat, 9 s, 5 worlds (seed
900001, the periodic-evaluation seed), each term's mean from 1.5 s on and the weighted reward.
Both score on the checkpoint's own training reward (its recipe's train_env: reward weights, speed
reward width, orientation width), not on the env's defaults: the sample-efficiency recipe trains
with speed_reward_scale 0.5 m/s where the env's default is 1.

    python scripts/fig_sample_efficiency/digit_tune/reward_terms.py CHECKPOINT SETTING [V ...]   (default -0.5 0.5 1.0)
"""

import sys
from pathlib import Path

import numpy as np
from constant_commands import actor, replay

from tsl_rl.checkpoint import checkpoint_recipe
from tsl_rl.experiment import env_kwargs

SETTLE = 50  # HL steps (1.5 s) left out after the start
REWARD_KEYS = ("reward_weights", "speed_reward_scale", "sigma_orient")


def training_reward(ck: str) -> dict:
    """The reward settings checkpoint `ck` was trained with (its recipe's train_env)."""
    train_env = env_kwargs(checkpoint_recipe(ck).get("train_env", {}))
    if missing := [k for k in REWARD_KEYS if k not in train_env]:
        raise SystemExit(f"checkpoint {ck!r}: its recipe's train_env lacks {missing}; expected a run's recipe.json "
                         f"(or <stem>.recipe.json) beside it with the training env's config")
    return {k: train_env[k] for k in REWARD_KEYS}


def main(ck: str, setting: str, speeds: list[float]) -> None:
    if not Path(ck).is_file():
        raise SystemExit(f"checkpoint {ck!r} not found; expected a .pt file (e.g. best_actor.pt)")
    reward = training_reward(ck)
    for v in speeds:
        ref, core = replay(setting, v, **reward)
        pol = actor(ck, v, **reward)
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
