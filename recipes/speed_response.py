"""Speed response of evaluated policies: per world, the delay that best aligns the walked speed with
the command, that correlation, and the largest rise and fall of the speed over 0.3 s
(tsl_rl.metrics.speed_response), read from evaluate_policy.py's CSVs (t_s, v_cmd, v_avg_<i>) or
fig_speed_tracking.py's (t_s, v_cmd, a column per condition).

    python recipes/speed_response.py results/digit_ppo/paper_s1/diagnosis_iter200/sweep_seed900001.csv
    python recipes/speed_response.py A.csv B.csv --out OUT.csv

Writes one row per CSV x world (or condition) to `out` (default: speed_response.csv beside the first CSV) and
prints the per-CSV medians. A policy that tracks well shows a lag near half its velocity window
(Digit's window is 0.8 s) and a correlation near 1; the iteration-200 Digit paper run showed 2.2-2.6 s.
"""

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import tyro

from tsl_rl.metrics import speed_response
from tsl_rl.tables import write_table


@dataclass
class Config:
    """Speed response of evaluation CSVs."""

    csvs: tyro.conf.Positional[tuple[Path, ...]] = field(default_factory=tuple)  # evaluation CSVs
    out: Path | None = None  # output CSV; default speed_response.csv beside the first input
    max_lag_s: float = 4.0  # s, the longest delay searched

    def __post_init__(self):
        if not self.csvs:
            raise ValueError("give at least one evaluate_policy.py CSV")
        if missing := [str(p) for p in self.csvs if not Path(p).is_file()]:
            raise ValueError(f"no such CSV: {missing}")


def read_eval_csv(path: Path) -> tuple[float, np.ndarray, np.ndarray, list[str]]:
    """(dt [s], v_cmd (T,), speeds (T, N) with NaN where a world had fallen, their column names)
    of an evaluate_policy.py CSV (columns v_avg_<i>) or a fig_speed_tracking.py one (a column per
    condition, e.g. R-FL-high)."""
    with open(path) as f:
        rows = list(csv.DictReader(f))
    if not rows or "t_s" not in rows[0] or "v_cmd" not in rows[0]:
        raise ValueError(f"{path} has no t_s and v_cmd columns: not an evaluate_policy.py or fig_speed_tracking.py CSV")
    cols = [k for k in rows[0] if k.startswith("v_avg_")]
    if not cols:  # fig_speed_tracking.py: every other column is one condition's walked speed
        cols = [k for k in rows[0] if k not in ("t_s", "v_cmd")]
    t = np.array([float(r["t_s"]) for r in rows])
    v = np.array([[float(r[c]) if r[c] != "" else np.nan for c in cols] for r in rows])
    return float(np.median(np.diff(t))), np.array([float(r["v_cmd"]) for r in rows]), v, cols


def main(cfg: Config) -> list[dict]:
    rows = []
    for path in cfg.csvs:
        dt, v_cmd, v, cols = read_eval_csv(path)
        r = speed_response(v_cmd, v, dt, max_lag_s=cfg.max_lag_s)
        for i, col in enumerate(cols):
            rows.append({"csv": str(path), "column": col, **{k: round(float(x[i]), 3) for k, x in r.items()}})
        print(f"{path}: median lag {np.nanmedian(r['lag_s']):.2f} s, corr {np.nanmedian(r['corr']):.2f}, "
              f"rate up {np.nanmedian(r['rate_up']):.2f} / down {np.nanmedian(r['rate_down']):.2f} m/s per s")
    out = cfg.out or Path(cfg.csvs[0]).parent / "speed_response.csv"
    write_table(out, rows)
    print(f"wrote {out}")
    return rows


if __name__ == "__main__":
    main(tyro.cli(Config, description=__doc__))
