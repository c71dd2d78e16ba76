"""Does an end-to-end checkpoint step? Constant forward commands, flat, 9 s, 5 worlds (seed 900001,
the periodic-evaluation seed): falls, the HL step of each fall, the mean v_avg from 1.5 s to the
fall, and the touchdowns. `replay:SETTING` instead of a checkpoint runs the zero action of a
residual tuning setting (recipes/fig_sample_efficiency.py SETTINGS): the reference gait replayed
on that setting's servos.

    python scripts/fig_sample_efficiency/digit_tune/constant_commands.py CHECKPOINT [V ...]   (default 0.5 0.8 1.0)
    python scripts/fig_sample_efficiency/digit_tune/constant_commands.py replay:residual_kp_x4_std_0.02_flat_fwd
"""

import sys
from pathlib import Path

import numpy as np

import envs
from envs import EnvFactory
from tsl_rl.experiment import run_policy

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "recipes"))
import fig_sample_efficiency  # noqa: E402


def replay(setting: str, v: float, **overrides) -> tuple[dict, object]:
    """Logs of the zero residual action on `setting`'s digit_e2e env at constant v (with each reward
    term as `terms/<name>`, as run_policy logs them), and the env core (its REWARD_TERMS, weights).
    overrides: env overrides on top of the setting's, e.g. a run's own reward (speed_reward_scale,
    reward_weights, sigma_orient)."""
    return replay_profile(setting, ((0.0, v, 0.0),), **overrides)


def replay_profile(setting: str, profile: tuple, **overrides) -> tuple[dict, object]:
    """The logs and core of `replay` over a speed profile ((t s, v_x, v_y m/s), ...), not one command."""
    if setting not in fig_sample_efficiency.SETTINGS:
        raise ValueError(f"unknown setting {setting!r}; expected one of {sorted(fig_sample_efficiency.SETTINGS)}")
    kw, _ = fig_sample_efficiency._e2e_overrides("digit", setting)
    if not kw.get("action_residual"):
        raise ValueError(f"setting {setting!r} is not a residual one: its zero action is no replay")
    core = envs.make_core("digit_e2e", num_worlds=5, speed_profile=profile, episode_steps=300,
                          **{**kw, "slope_range_deg": (0.0, 0.0), **overrides})
    core.seed_np(900_001)
    core.reset_np()
    keys = ("terminated", "info/v_avg", "info/step_count", *(f"terms/{k}" for k in core.REWARD_TERMS))
    logs = {k: [] for k in keys}
    for _ in range(300):
        _, _, term, _, info = core.step_np(np.zeros((5, core.low.size)))
        logs["terminated"].append(term[:, None])
        logs["info/v_avg"].append(info["v_avg"])
        logs["info/step_count"].append(info["step_count"])
        for j, k in enumerate(core.REWARD_TERMS):
            logs[f"terms/{k}"].append(core.terms[:, j:j + 1].copy())
    return {k: np.array(v) for k, v in logs.items()}, core


def actor(checkpoint: str, v: float, **overrides) -> dict:
    """run_policy's logs of `checkpoint`'s actor at constant v: 5 worlds, 9 s, flat, seed 900001
    (overrides as in replay)."""
    return run_policy(checkpoint, "", 5, 900_001, env_factory=EnvFactory, speed_profile=((0.0, v, 0.0),),
                      episode_steps=300, slope_range_deg=(0.0, 0.0), **overrides)[0]


if __name__ == "__main__":
    ck, speeds = sys.argv[1], [float(v) for v in sys.argv[2:]] or [0.5, 0.8, 1.0]
    for v in speeds:
        logs = replay(ck.split(":", 1)[1], v)[0] if ck.startswith("replay:") else actor(ck, v)
        term = logs["terminated"][..., 0]
        fell = term.any(0)
        first = np.where(fell, term.argmax(0), len(term))
        va, steps = logs["info/v_avg"][..., 0], logs["info/step_count"][..., 0]
        mean_v = [float(np.mean(va[50:f, i])) if f > 60 else float("nan") for i, f in enumerate(first)]
        print(f"v_d {v}: falls {int(fell.sum())}/5 at HL step {first.tolist()}; mean v_avg from 1.5 s to the fall "
              f"{np.round(mean_v, 2).tolist()}; touchdowns {[int(steps[f - 1, i]) for i, f in enumerate(first)]}")
