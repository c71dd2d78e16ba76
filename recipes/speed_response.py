"""Speed response of evaluated policies: per world, the delay that best aligns the walked speed with
the command, that correlation, and the largest rise and fall of the speed over 0.3 s
(tsl_rl.metrics.speed_response), read from evaluate_policy.py's CSVs (t_s, v_cmd, v_avg_<i>).

    python recipes/speed_response.py results/digit_ppo/paper_s1/diagnosis_iter200/sweep_seed900001.csv
    python recipes/speed_response.py A.csv B.csv --out OUT.csv

Writes one row per CSV x world to `out` (default: speed_response.csv beside the first CSV) and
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

    csvs: tyro.conf.Positional[tuple[Path, ...]] = field(default_factory=tuple)  # evaluate_policy.py CSVs
    out: Path | None = None  # output CSV; default speed_response.csv beside the first input
    max_lag_s: float = 4.0  # s, the longest delay searched

    def __post_init__(self):
        if not self.csvs:
            raise ValueError("give at least one evaluate_policy.py CSV")
        if missing := [str(p) for p in self.csvs if not Path(p).is_file()]:
            raise ValueError(f"no such CSV: {missing}")


def read_eval_csv(path: Path) -> tuple[float, np.ndarray, np.ndarray]:
    """(dt [s], v_cmd (T,), v_avg (T, N) with NaN where a world had fallen) of one CSV."""
    with open(path) as f:
        rows = list(csv.DictReader(f))
    worlds = sorted(int(k.split("_")[-1]) for k in rows[0] if k.startswith("v_avg_")) if rows else []
    if not worlds or "v_cmd" not in rows[0]:
        raise ValueError(f"{path} is not an evaluate_policy.py CSV (needs t_s, v_cmd, v_avg_<i> columns)")
    t = np.array([float(r["t_s"]) for r in rows])
    v = np.array([[float(r[f"v_avg_{i}"]) if r[f"v_avg_{i}"] != "" else np.nan for i in worlds] for r in rows])
    return float(np.median(np.diff(t))), np.array([float(r["v_cmd"]) for r in rows]), v


def main(cfg: Config) -> list[dict]:
    rows = []
    for path in cfg.csvs:
        dt, v_cmd, v = read_eval_csv(path)
        r = speed_response(v_cmd, v, dt, max_lag_s=cfg.max_lag_s)
        for i in range(v.shape[1]):
            rows.append({"csv": str(path), "world": i, **{k: round(float(x[i]), 3) for k, x in r.items()}})
        print(f"{path}: median lag {np.nanmedian(r['lag_s']):.2f} s, corr {np.nanmedian(r['corr']):.2f}, "
              f"rate up {np.nanmedian(r['rate_up']):.2f} / down {np.nanmedian(r['rate_down']):.2f} m/s per s")
    out = cfg.out or Path(cfg.csvs[0]).parent / "speed_response.csv"
    write_table(out, rows)
    print(f"wrote {out}")
    return rows


if __name__ == "__main__":
    main(tyro.cli(Config, description=__doc__))
