"""Which reward terms an end-to-end checkpoint earns against its setting's zero residual (the
reference gait replayed on the setting's servos): constant commands, flat, 9 s, 5 worlds (seed
900001, the periodic-evaluation seed), each term's mean from 1.5 s on and the weighted reward.

    python scripts/fig_sample_efficiency/digit_tune/reward_terms.py CHECKPOINT SETTING [V ...]   (default -0.5 0.5 1.0)
"""

import sys
from pathlib import Path

import numpy as np

import envs
from envs import EnvFactory
from tsl_rl.experiment import run_policy

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "recipes"))
import fig_sample_efficiency  # noqa: E402

SETTLE = 50  # HL steps (1.5 s) left out after the start


def main(ck: str, setting: str, speeds: list[float]) -> None:
    if setting not in fig_sample_efficiency.SETTINGS:
        raise SystemExit(f"unknown setting {setting!r}; expected one of {sorted(fig_sample_efficiency.SETTINGS)}")
    if not Path(ck).is_file():
        raise SystemExit(f"checkpoint {ck!r} not found; expected a .pt file (e.g. best_actor.pt)")
    kw, _ = fig_sample_efficiency._e2e_overrides("digit", setting)
    if not kw.get("action_residual"):
        raise SystemExit(f"setting {setting!r} is not a residual one: its zero action is no replay")
    for v in speeds:
        core = envs.make_core("digit_e2e", num_worlds=5, speed_profile=((0.0, v, 0.0),), episode_steps=300,
                              **{**kw, "slope_range_deg": (0.0, 0.0)})
        core.seed_np(900_001)
        core.reset_np()
        replay = []
        for _ in range(300):
            core.step_np(np.zeros((5, core.low.size)))
            replay.append(core.terms.copy())
        replay = np.array(replay)[SETTLE:].mean((0, 1)).astype(np.float64)
        logs = run_policy(ck, "", 5, 900_001, env_factory=EnvFactory, speed_profile=((0.0, v, 0.0),),
                          episode_steps=300, slope_range_deg=(0.0, 0.0))[0]
        actor = np.stack([logs[f"terms/{k}"][..., 0] for k in core.REWARD_TERMS], -1)
        actor = actor[SETTLE:].mean((0, 1)).astype(np.float64)
        w, names = np.asarray(core.weights), " ".join(core.REWARD_TERMS)
        print(f"v_d {v}: weights ({names}) {np.round(w, 3).tolist()}; speed_reward_scale "
              f"{core.cfg.reward.speed_reward_scale}; replay {np.round(replay, 3).tolist()} reward {replay @ w:.3f}; "
              f"actor {np.round(actor, 3).tolist()} reward {actor @ w:.3f}", flush=True)


if __name__ == "__main__":
    if len(sys.argv) < 3:
        raise SystemExit(__doc__)
    main(sys.argv[1], sys.argv[2], [float(v) for v in sys.argv[3:]] or [-0.5, 0.5, 1.0])
