"""Digit training throughput under each low level: the same short training run (the main job's
collector layout per worker: 8 worlds x 150 HL steps per batch, LSTM 2 x 256, one process, one
thread) with the compiled C++ TSID (QP solver ProxQP, then eiquadprog: TSIDConfig.compiled_qp)
and with the Python reference, in one process on the same machine state.

    python bench/bench_digit_training.py [--iterations 2] [--worlds 8] [--steps 150]

Reads each run's metrics.csv: collection samples/s = frames / time_collect_s, learner samples/s
= frames / time_learn_s, total = frames / (collect + learn), the learner's share of the
iteration. Appends rows to bench/results_digit_training.md.
"""

import argparse
import csv
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "recipes"))
from task_space_ppo import Config, main  # noqa: E402

from tsl_rl.collect import CollectorConfig  # noqa: E402
from tsl_rl.policy import PolicyConfig  # noqa: E402
from tsl_rl.train import LogConfig, TrainConfig  # noqa: E402


def run(low_level: str, iterations: int, worlds: int, steps: int, root: Path, qp: str = "proxqp") -> dict:
    name = low_level if low_level == "python" else f"{low_level} ({qp})"
    run_dir = root / name.replace(" ", "_").replace("(", "").replace(")", "")
    cfg = Config(train=TrainConfig(iterations=iterations, steps_per_iter=steps, policy=PolicyConfig(hidden=256),
                                   collector=CollectorConfig(backend="single"),
                                   log=LogConfig(run_dir=str(run_dir), wandb=False, progress=False, eval_every=0,
                                                 checkpoint_every=iterations)),
                 num_worlds=worlds, eval_worlds=1, slope_max_deg=10.0, eval_video=False)
    main("digit", cfg, {"low_level": low_level, "tsid": {"compiled_qp": qp}})
    with open(run_dir / "metrics.csv") as f:
        rows = list(csv.DictReader(f))
    frames = sum(float(r["frames"]) - (float(rows[i - 1]["frames"]) if i else 0.0) for i, r in enumerate(rows))
    t_col = sum(float(r["time_collect_s"]) for r in rows)
    t_learn = sum(float(r["time_learn_s"]) for r in rows)
    return {"low_level": name, "frames": frames, "collect": frames / t_col, "learn": frames / t_learn,
            "total": frames / (t_col + t_learn), "learner_share": t_learn / (t_col + t_learn)}


def main_bench():
    p = argparse.ArgumentParser()
    p.add_argument("--iterations", type=int, default=2)
    p.add_argument("--worlds", type=int, default=8)
    p.add_argument("--steps", type=int, default=150)
    a = p.parse_args()
    torch.set_num_threads(1)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    with tempfile.TemporaryDirectory() as tmp:
        rows = [run("compiled", a.iterations, a.worlds, a.steps, Path(tmp), qp) for qp in ("proxqp", "eiquadprog")]
        rows.append(run("python", a.iterations, a.worlds, a.steps, Path(tmp)))
    base = rows[-1]
    head = ("| date | commit | machine | low level | worlds x steps x iterations | collect samples/s | "
            "learner samples/s | total samples/s | learner share | collect vs python | total vs python |")
    lines = [f"| {time.strftime('%Y-%m-%d')} | {commit} | {platform.processor() or platform.machine()} 1thr | "
             f"{r['low_level']} | {a.worlds} x {a.steps} x {a.iterations} | {r['collect']:.0f} | {r['learn']:.0f} | "
             f"{r['total']:.0f} | {r['learner_share']:.2f} | {r['collect'] / base['collect']:.2f} | "
             f"{r['total'] / base['total']:.2f} |" for r in rows]
    print(head)
    print("\n".join(lines))
    out = Path(__file__).parent / "results_digit_training.md"
    if not out.exists():
        out.write_text("# Digit training throughput (bench_digit_training.py)\n\n" + head + "\n|" + "---|" * 11 + "\n")
    with out.open("a") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main_bench()
