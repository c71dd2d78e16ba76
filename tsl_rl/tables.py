"""Evaluation tables: one row per episode (episode_table), written and read back as CSV
(atomically), and the checkpoint hash each row names."""

import csv
import hashlib
import io
from pathlib import Path

import numpy as np

from tsl_rl.io import atomic_write_text
from tsl_rl.metrics import alive_mask, speed_rmse


def file_sha256(path) -> str:
    """sha256 of a file (hex); raises FileNotFoundError naming a missing file."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"checkpoint {path} does not exist")
    return hashlib.sha256(path.read_bytes()).hexdigest()


def episode_table(logs: dict, dt: float, settle_steps: int, params: dict, checkpoint=None) -> list[dict]:
    """One row per world (episode) of a TaskSpaceEnv rollout (tsl_rl.rollout.rollout logs):
    `params` (scenario parameters), checkpoint name and sha256 (first 12 hex digits), speed RMSE
    of v_x and v_y before the fall without the first settle_steps after command changes [m/s],
    fell, time of the fall [s] (nan if none), |L_CoM| mean and max before the fall [kg m^2/s]."""
    term = logs["terminated"][..., 0].astype(bool)
    alive = alive_mask(term)
    rx, ry = speed_rmse(logs, settle_steps, "x"), speed_rmse(logs, settle_steps, "y")
    L = np.abs(logs["info/L_com"][..., 0]) if "info/L_com" in logs else None
    ck = {"checkpoint": Path(checkpoint).name, "checkpoint_sha256": file_sha256(checkpoint)[:12]} if checkpoint else {}
    rows = []
    for i in range(term.shape[1]):
        fell = bool(term[:, i].any())
        row = {**params, "world": i, **ck, "steps": int(alive[:, i].sum()), "rmse_vx": float(rx[i]),
               "rmse_vy": float(ry[i]), "fell": int(fell),
               "t_fall_s": float((np.argmax(term[:, i]) + 1) * dt) if fell else float("nan")}
        if L is not None:
            row["L_com_abs_mean"] = float(L[alive[:, i], i].mean())
            row["L_com_abs_max"] = float(L[alive[:, i], i].max())
        rows.append(row)
    return rows


def write_table(path, rows: list[dict]) -> None:
    """Rows of scalars -> CSV (atomic); the header is every row's keys in the order they first
    appear (the first row's first), and a row without a key leaves its cell empty."""
    buf = io.StringIO()
    fields = list(dict.fromkeys(k for r in rows for k in r))
    w = csv.DictWriter(buf, fieldnames=fields, restval="", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    atomic_write_text(path, buf.getvalue())


def read_table(path) -> list[dict]:
    """write_table's CSV back: rows of dicts, numbers as floats, other text kept; a clear error
    when the file is missing."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"table {path} does not exist")

    def value(text: str):
        try:
            return float(text)
        except ValueError:
            return text

    with path.open() as f:
        return [{k: value(v) for k, v in r.items()} for r in csv.DictReader(f)]
