"""W&B logging of a figure recipe's results: config, scalars, the PNGs and the CSV tables.

Offline by default (WANDB_MODE=offline unless the caller asks for online); the run directory
goes under `wandb_dir` (runs/ by default, git-ignored), never beside the committed results.
"""

import csv
import os
from pathlib import Path


def log_figure_run(name: str, config: dict, scalars: dict, images: dict, tables: dict,
                   project: str = "tsl-rl-figures", wandb_dir: str = "runs/wandb_figures",
                   online: bool = False, videos: dict | None = None) -> str:
    """One W&B run holding a figure's outputs; returns the run's local files directory.

    images: {key: PNG path}; tables: {key: CSV path} (logged as wandb.Table); videos: {key: GIF
    or MP4 path} (wandb.Video).
    """
    os.environ.setdefault("WANDB_MODE", "online" if online else "offline")
    os.environ.setdefault("WANDB_SILENT", "true")
    import wandb  # noqa: PLC0415  (heavy; only recipes that log pay for it)

    Path(wandb_dir).mkdir(parents=True, exist_ok=True)
    run = wandb.init(project=project, name=name, config=config, dir=wandb_dir,
                     mode="online" if online else "offline", reinit="finish_previous")
    payload = dict(scalars)
    for key, path in images.items():
        payload[key] = wandb.Image(str(path))
    for key, path in (videos or {}).items():
        payload[key] = wandb.Video(str(path))
    for key, path in tables.items():
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
        payload[key] = wandb.Table(columns=rows[0], data=rows[1:])
    run.log(payload)
    local = run.dir
    run.finish()
    return local
