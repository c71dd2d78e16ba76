"""Two or more training runs side by side at equal iterations (equal samples when their batches
are the same size, as for the Digit paper presets): per window of W iterations, each run's mean
training-batch episode length (HL steps), speed error |v_avg_x - v_des_x| (`speed_abs_err`) and
falls per batch, and each periodic SWEEP evaluation in the window (falls of the evaluation worlds,
settled and fall-penalized RMSE). Reads only each run's metrics.csv and eval.csv (a run dir under
runs/ or its snapshot under results/), so it is cheap beside a training.

    python scripts/digit_ppo/compare_runs.py [--window W] [--from I] [--to J] NAME=DIR NAME=DIR ...
    e.g. ... --window 20 --from 200 paper3_s1=results/digit_ppo/paper3_s1 paper4_s1=runs/digit_paper4_s1

Windows are [I + k W + 1, I + (k + 1) W]; a run's window is left out once the run has fewer
iterations than its end, so every number in a row covers the same iterations.
"""

import argparse
import csv
import sys
from pathlib import Path


def _read(path: Path) -> list[dict[str, str]]:
    if not path.is_file():
        raise SystemExit(f"{path}: no such file (expected a run dir with metrics.csv and eval.csv)")
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def _mean(rows: list[dict[str, str]], key: str) -> float:
    values = [float(r[key]) for r in rows if r.get(key, "") not in ("", "nan")]
    return sum(values) / len(values) if values else float("nan")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", metavar="NAME=DIR")
    parser.add_argument("--window", type=int, default=20, help="iterations per row (default 20)")
    parser.add_argument("--from", dest="start", type=int, default=0, help="first window starts after I")
    parser.add_argument("--to", dest="stop", type=int, default=None, help="last iteration (default: all)")
    args = parser.parse_args(argv)
    if args.window < 1:
        raise SystemExit(f"--window {args.window}: expected a positive number of iterations")
    runs = {}
    for spec in args.runs:
        name, sep, directory = spec.partition("=")
        if not sep or not name or not directory:
            raise SystemExit(f"{spec!r}: expected NAME=DIR, e.g. paper4_s1=runs/digit_paper4_s1")
        run_dir = Path(directory)
        runs[name] = (_read(run_dir / "metrics.csv"), _read(run_dir / "eval.csv"))
    last = max(int(float(m[-1]["iteration"])) for m, _ in runs.values() if m)
    stop = last if args.stop is None else min(args.stop, last)
    print("iterations | run | samples at end | episode length | speed error [m/s] | falls per batch"
          " | evaluations (iteration: falls, settled, penalized)")
    lo = args.start
    while lo + args.window <= stop:
        hi = lo + args.window
        for name, (metrics, evals) in runs.items():
            rows = [r for r in metrics if lo < int(float(r["iteration"])) <= hi]
            if not rows or int(float(rows[-1]["iteration"])) < hi:
                continue
            ev = [e for e in evals if lo < int(e["iteration"]) <= hi]
            ev_text = "; ".join(f"{e['iteration']}: {int(float(e['falls']))}, {float(e['speed_rmse_settled']):.2f},"
                                f" {float(e['speed_rmse_penalized']):.2f}" for e in ev)
            print(f"{lo + 1}-{hi} | {name} | {int(float(rows[-1]['frames']))} | {_mean(rows, 'episode_length'):.0f}"
                  f" | {_mean(rows, 'speed_abs_err'):.3f} | {_mean(rows, 'falls'):.1f} | {ev_text}")
        lo = hi


if __name__ == "__main__":
    main(sys.argv[1:])
