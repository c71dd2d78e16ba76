"""Soak (slow suite): a Digit training under Ray with 2 collector workers, one worker killed every
3 iterations, the trainer SIGTERMed twice and resumed with `resume="auto"`. The metrics hold
every iteration exactly once, and the final weights are bit-identical to an uninterrupted run's
without any kill (the retried batch of a restarted collector is the batch a resume collects:
the per-iteration seed and the restored RNG state fix it)."""

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

from tsl_rl import checkpoint as ckpt_io

ROOT = Path(__file__).resolve().parents[1]
ITERATIONS = 12
SCRIPT = """
import sys
sys.path.insert(0, {root!r})
import ray
import tsl_rl.train as train_mod
from envs import EnvFactory
from tsl_rl.collect import CollectorConfig
from tsl_rl.policy import PolicyConfig
from tsl_rl.ppo import PPOConfig
from tsl_rl.train import LogConfig, TrainConfig, TrainingEnvFactory, train

run_dir, kill = sys.argv[1], sys.argv[2] == "kill"
policy = PolicyConfig(hidden=16, layers=1)
collectors = []
orig = train_mod.make_collector
def spy(*a, **k):
    col = orig(*a, **k)
    collectors.append(col)
    return col
train_mod.make_collector = spy
def eval_fn(actor):  # every 3rd iteration: kill one Ray collector worker (as a node would lose it)
    if kill:
        ray.kill(collectors[-1].remote_collectors[0], no_restart=True)
        print("killed a worker", flush=True)
    return {{}}
cfg = TrainConfig(seed=4, iterations={iterations}, steps_per_iter=8, learner_threads=1, collector_restarts=20,
                  policy=policy, ppo=PPOConfig(epochs=1, segment_length=8, minibatch_segments=4),
                  collector=CollectorConfig(backend="ray", workers=2, ray_cpus_per_worker=0.5, ray_memory_mb=512),
                  log=LogConfig(run_dir=run_dir, wandb=False, progress=False, checkpoint_every=1, eval_every=3))
train(cfg, TrainingEnvFactory(EnvFactory("digit", num_worlds=1), policy), eval_fn, resume="auto")
"""


def _iterations(run: Path) -> list[int]:
    with (run / "metrics.csv").open() as f:
        return [int(r["iteration"]) for r in csv.DictReader(f)]


@pytest.mark.fault(
    "soak",
    fault=("soak: a Digit training under Ray with 2 workers, a worker killed (`ray.kill`) every 3 "
           'iterations, the trainer SIGTERMed twice and resumed with `resume="auto"`'),
    behaviour=("metrics hold iterations 1..12 exactly once; the final weights equal, bit for bit, an "
               "uninterrupted run's without kills (2026-12-18: 78 s for the interrupted run)"),
    counter="exit 143 per SIGTERM, `RuntimeWarning` per collector restart",
    note="`-m slow`",
)
@pytest.mark.slow
def test_ray_digit_training_survives_worker_kills_and_two_sigterms(tmp_path):
    env = {**os.environ, "OMP_NUM_THREADS": "1", "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0",
           "RAY_AUTH_MODE": "disabled", "RAY_USAGE_STATS_ENABLED": "0", "WANDB_MODE": "offline"}
    script = SCRIPT.format(root=str(ROOT), iterations=ITERATIONS)
    soak, ref = tmp_path / "soak", tmp_path / "ref"
    t0 = time.time()
    for stop_after in (4, 8):  # SIGTERM once the run has logged this many iterations
        proc = subprocess.Popen([sys.executable, "-c", script, str(soak), "kill"], env=env, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE)
        deadline = time.time() + 900
        while proc.poll() is None and time.time() < deadline:
            if (soak / "metrics.csv").exists() and len(_iterations(soak)) >= stop_after:
                break
            time.sleep(0.2)
        assert proc.poll() is None, proc.stderr.read().decode()[-3000:]
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=600)
        assert proc.returncode == 143, err.decode()[-3000:]
        assert b"killed a worker" in out
    res = subprocess.run([sys.executable, "-c", script, str(soak), "kill"], env=env, capture_output=True, timeout=900)
    assert res.returncode == 0, res.stderr.decode()[-3000:]
    t_soak = time.time() - t0
    res = subprocess.run([sys.executable, "-c", script, str(ref), "nokill"], env=env, capture_output=True, timeout=900)
    assert res.returncode == 0, res.stderr.decode()[-3000:]
    assert _iterations(soak) == list(range(1, ITERATIONS + 1))  # continuous, each iteration once
    a = ckpt_io.load_latest_good(soak / "checkpoints")[1]
    b = ckpt_io.load_latest_good(ref / "checkpoints")[1]
    assert a["iteration"] == b["iteration"] == ITERATIONS and a["frames"] == b["frames"]
    for part in ("actor", "critic"):
        for k in b[part]:
            assert torch.equal(a[part][k], b[part][k]), (part, k)
    print(f"soak: {ITERATIONS} iterations with worker kills and 2 SIGTERM resumes in {t_soak:.0f} s")
