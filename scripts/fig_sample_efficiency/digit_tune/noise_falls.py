"""How often does a residual setting's zero action fall under the training env's conditions when
Gaussian noise is added to it, as PPO's exploration does? The env is built from a run's recipe
(`train_env`: commands resampled within episodes, ramps, slopes, pushes, as that run trained); the
action each HL step is N(0, sigma^2) per joint (rad, the residual about the reference), iid. 16
worlds x 300 HL steps, worlds reset when they fall; prints the falls per 1,000 HL steps and the
mean length of the episodes that ended, for each sigma.

    python scripts/fig_sample_efficiency/digit_tune/noise_falls.py RUN_DIR [SIGMA ...]   (default 0 0.02 0.05)
"""

import json
import sys
from pathlib import Path

import numpy as np

import envs
from tsl_rl.experiment import env_kwargs

WORLDS, STEPS, SEED = 16, 300, 12345


def train_env_kw(run: Path) -> dict:
    """The env overrides that rebuild run's training env (its recipe.json's train_env)."""
    path = run / "recipe.json"
    if not path.is_file():
        raise SystemExit(f"{run} has no recipe.json; expected a training run dir")
    recipe = json.loads(path.read_text())
    cfg = recipe.get("train_env")
    if not cfg or recipe.get("env") != "digit_e2e" or not cfg.get("action_residual"):
        raise SystemExit(f"{run}: expected a residual digit_e2e run (its recipe's env is {recipe.get('env')!r})")
    return {k: v for k, v in env_kwargs(cfg).items() if k not in ("robot", "num_worlds", "extra")}


def main(run: Path, sigmas: list[float]) -> None:
    kw = train_env_kw(run)
    for sigma in sigmas:
        core = envs.make_core("digit_e2e", num_worlds=WORLDS, **kw)
        core.seed_np(SEED)
        core.reset_np()
        rng = np.random.default_rng(SEED)
        falls, lengths, age = 0, [], np.zeros(WORLDS, dtype=int)
        for _ in range(STEPS):
            a = sigma * rng.standard_normal((WORLDS, core.low.size))
            _, _, term, trunc, _ = core.step_np(np.clip(a, core.low, core.high))
            age += 1
            term = np.asarray(term, dtype=bool).reshape(-1)
            done = term | np.asarray(trunc, dtype=bool).reshape(-1)
            falls += int(term.sum())
            lengths += age[done].tolist()
            age[done] = 0
            if done.any():
                core.reset_np(done)
        print(f"{run.name} sigma {sigma} rad: {falls} falls in {WORLDS * STEPS} HL steps "
              f"({1000 * falls / (WORLDS * STEPS):.1f} per 1,000); ended episodes' mean length "
              f"{np.mean(lengths) if lengths else float('nan'):.1f} HL steps ({len(lengths)} ended)", flush=True)


if __name__ == "__main__":
    if len(sys.argv) < 2:
        raise SystemExit(__doc__)
    main(Path(sys.argv[1]), [float(s) for s in sys.argv[2:]] or [0.0, 0.02, 0.05])
