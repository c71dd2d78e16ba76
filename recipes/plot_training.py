"""Learning curves of a run: return and speed error vs samples and vs wall time (CSV + PNG).

    python recipes/plot_training.py --run-dir runs/rabbit_ppo --out results/rabbit_ppo
"""

import csv
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import tyro

from tsl_rl.plots import continuous_wall, training_curves


@dataclass
class Config:
    """Plot a run's curves and copy its CSV logs and config next to the PNG."""

    run_dir: Path
    out: Path  # a folder (curves.png inside) or a .png file


def _columns(path: Path) -> dict:
    if not path.exists():
        return {}
    rows = list(csv.DictReader(path.open()))
    return {k: np.array([float(r[k]) if r[k] not in ("", None) else np.nan for r in rows]) for k in rows[0]} \
        if rows else {}


def main(cfg: Config) -> Path:
    """Returns the PNG's path: <out>/curves.png, or `out` itself when it names a .png file (the
    CSVs and config then go beside it)."""
    if not (cfg.run_dir / "metrics.csv").is_file():
        raise ValueError(f"--run-dir {cfg.run_dir}: no metrics.csv there (a training run dir is expected)")
    png = cfg.out if cfg.out.suffix.lower() == ".png" else cfg.out / "curves.png"
    png.parent.mkdir(parents=True, exist_ok=True)
    metrics, evals = _columns(cfg.run_dir / "metrics.csv"), _columns(cfg.run_dir / "eval.csv")
    for name in ("metrics.csv", "eval.csv", "config.json"):
        if (cfg.run_dir / name).exists():
            shutil.copy(cfg.run_dir / name, png.parent / name)
    training_curves(metrics, evals, png, f"{cfg.run_dir.name}: "
                    f"{int(metrics['frames'][-1])} samples, {continuous_wall(metrics)[-1] / 60:.0f} min")
    print(f"wrote {png}")
    return png


if __name__ == "__main__":
    main(tyro.cli(Config, description=__doc__))
