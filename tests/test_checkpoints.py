
"""Checkpoints: checksummed atomic files, damaged newest file skipped on resume, kill -9 loses at
most one iteration."""

import csv
import hashlib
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


def test_save_load_roundtrip_and_digest(tmp_path):
    p = tmp_path / "iter_000001.pt"
    digest = ckpt_io.save(p, {"iteration": 1, "w": torch.arange(5.0)})
    assert ckpt_io.digest_path(p).read_text().strip() == digest
    assert torch.equal(ckpt_io.load(p)["w"], torch.arange(5.0))
    assert not list(tmp_path.glob(".*"))  # no temporary files left


class _Payload:
    """Unpickling this runs os.system (what a hostile checkpoint would do)."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


@pytest.mark.fault(
    "code_running_checkpoint",
    fault=("checkpoint with a code-running pickle payload (`__reduce__`; its `.sha256` written by the same "
           "person)"),
    behaviour=("loaded with `torch.load(weights_only=True)`: only tensors, containers and plain types are "
               'unpickled; anything else is a `CheckpointError` ("could run code") and nothing runs'),
    counter="the error names the file",
)
def test_a_checkpoint_cannot_run_code_when_loaded(tmp_path):
    marker = tmp_path / "ran"
    path = tmp_path / "evil.pt"
    ckpt_io.save(path, {"iteration": 1, "model": {"w": torch.zeros(2)}, "x": _Payload(marker)})  # with its sha256
    with pytest.raises(ckpt_io.CheckpointError, match="could run code"):
        ckpt_io.load(path)
    assert not marker.exists()


@pytest.mark.fault(
    "damaged_checkpoint",
    fault="corrupt / truncated / garbage checkpoint",
    behaviour=("`CheckpointError` naming the file (sha256 mismatch or unreadable); `--resume` warns, skips it "
               "and uses the previous good one; the resume renames the damaged file `<name>.damaged`, so it is "
               "kept for inspection: the resumed run's next checkpoint of that iteration cannot overwrite it "
               "and pruning cannot delete it (before: overwritten one iteration later)"),
    counter="`RuntimeWarning` with the file name",
    note="truncated, flipped bytes, garbage without digest",
)
@pytest.mark.parametrize("damage", ["truncate", "flip", "garbage_no_digest"])
def test_damaged_checkpoint_is_named_and_previous_is_used(tmp_path, damage):
    for it in (1, 2, 3):
        ckpt_io.save(tmp_path / f"iter_{it:06d}.pt", {"iteration": it})
    bad = tmp_path / "iter_000003.pt"
    data = bad.read_bytes()
    if damage == "truncate":
        bad.write_bytes(data[: len(data) // 2])
    elif damage == "flip":
        bad.write_bytes(data[:-10] + bytes(b ^ 0xFF for b in data[-10:]))
    else:
        bad.write_bytes(b"not a checkpoint")
        ckpt_io.digest_path(bad).unlink()
    bad_bytes = bad.read_bytes()
    with pytest.raises(ckpt_io.CheckpointError, match="iter_000003.pt"):
        ckpt_io.load(bad)
    with pytest.warns(RuntimeWarning, match="iter_000003.pt"):
        path, ck = ckpt_io.load_latest_good(tmp_path)
    assert path.name == "iter_000002.pt" and ck["iteration"] == 2
    assert bad.exists()  # a read-only look leaves the folder as it was
    # the trainer's resume sets the damaged file aside, so its next iteration-3 checkpoint and the
    # pruning cannot overwrite or delete it
    with pytest.warns(RuntimeWarning, match="kept as iter_000003.pt.damaged"):
        path, _ = ckpt_io.load_latest_good(tmp_path, set_aside=True)
    assert path.name == "iter_000002.pt" and not bad.exists()
    kept = tmp_path / "iter_000003.pt.damaged"
    assert kept.read_bytes() == (b"not a checkpoint" if damage == "garbage_no_digest" else bad_bytes)
    ckpt_io.save(bad, {"iteration": 3})
    ckpt_io.prune(tmp_path, 1)
    assert kept.exists() and ckpt_io.load(bad)["iteration"] == 3
    assert ckpt_io.load_latest_good(tmp_path)[0] == bad


def test_no_readable_checkpoint_is_an_error(tmp_path):
    with pytest.raises(ckpt_io.CheckpointError, match="no checkpoint"):
        ckpt_io.load_latest_good(tmp_path)
    (tmp_path / "iter_000001.pt").write_bytes(b"x")
    with pytest.raises(ckpt_io.CheckpointError, match="no readable checkpoint"), pytest.warns(RuntimeWarning):
        ckpt_io.load_latest_good(tmp_path)
    with pytest.raises(ckpt_io.CheckpointError, match="does not exist"):
        ckpt_io.load(tmp_path / "missing.pt")


def test_prune_keeps_newest_with_digests(tmp_path):
    for it in range(1, 6):
        ckpt_io.save(tmp_path / f"iter_{it:06d}.pt", {"iteration": it})
    ckpt_io.prune(tmp_path, 2)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "iter_000004.pt", "iter_000004.pt.sha256", "iter_000005.pt", "iter_000005.pt.sha256"]


def _rows(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with path.open() as f:
        return list(csv.DictReader(f))


@pytest.mark.fault(
    "checkpoint_write_killed",
    fault="checkpoint write interrupted (`kill -9`)",
    behaviour=("digest first, then the checkpoint, each via temporary file + fsync + rename: a checkpoint is "
               "either complete or absent"),
    note=("a Pendulum run killed after 4 logged iterations; at most one iteration lost; the resumed run logs "
          "iterations 1..12 exactly once"),
)
def test_kill_9_loses_at_most_one_iteration_and_resumes(tmp_path):
    run = tmp_path / "run"
    cmd = [sys.executable, str(ROOT / "recipes/gym_ppo.py"), "--train.iterations", "12", "--train.steps-per-iter",
           "50", "--num-envs", "2", "--train.log.run-dir", str(run), "--train.log.checkpoint-every", "1",
           "--train.log.eval-every", "0", "--train.log.no-progress", "--train.log.no-wandb",
           "--train.ppo.epochs", "1", "--train.ppo.minibatch-segments", "2"]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.time() + 240
    while len(_rows(run / "metrics.csv")) < 4 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.2)
    assert proc.poll() is None, proc.stderr.read().decode()[-2000:]
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    logged = int(_rows(run / "metrics.csv")[-1]["iteration"])
    path, ck = ckpt_io.load_latest_good(run / "checkpoints")
    assert ck["iteration"] >= logged - 1  # at most one iteration lost
    res = subprocess.run(cmd + ["--resume", str(run)], cwd=ROOT, env=env, capture_output=True, timeout=300)
    assert res.returncode == 0, res.stderr.decode()[-2000:]
    its = [int(r["iteration"]) for r in _rows(run / "metrics.csv")]
    assert its == list(range(1, 13))  # each iteration once: rows after the checkpoint were dropped
    assert ckpt_io.load_latest_good(run / "checkpoints")[1]["iteration"] == 12


def test_save_actor_only_keeps_the_actor_and_the_recipe(tmp_path):
    import json  # noqa: PLC0415

    from tsl_rl.checkpoint import CheckpointError, load, save, save_actor_only  # noqa: PLC0415

    run = tmp_path / "run"
    actor = {"w": torch.arange(6.0).reshape(2, 3)}
    src = run / "checkpoints" / "iter_000010.pt"
    src.parent.mkdir(parents=True)
    save(src, {"iteration": 10, "frames": 960, "wall_s": 3.5, "actor": actor, "critic": {"v": torch.ones(3)},
               "optim": {"state": {}}, "torch_rng": torch.get_rng_state(), "config": {"seed": 0}})
    with pytest.raises(CheckpointError, match="no recipe.json"):
        save_actor_only(src, tmp_path / "actor.pt")
    (run / "recipe.json").write_text(json.dumps({"robot": "rabbit", "env_overrides": {"kp": [1.0]}}))
    save_actor_only(src, tmp_path / "actor.pt")
    slim = load(tmp_path / "actor.pt")  # digest verified
    assert set(slim) == {"iteration", "frames", "wall_s", "actor", "config", "recipe", "note"}
    assert slim["recipe"]["robot"] == "rabbit"  # from recipe.json when the checkpoint has none
    assert torch.equal(slim["actor"]["w"], actor["w"]) and slim["iteration"] == 10
    assert json.loads((tmp_path / "actor.recipe.json").read_text())["env_overrides"] == {"kp": [1.0]}
    bad = run / "checkpoints" / "bad.pt"
    save(bad, {"config": {}})
    with pytest.raises(CheckpointError, match="lacks"):
        save_actor_only(bad, tmp_path / "bad_actor.pt")
    # in place, in a results folder (recipe.json beside it): the same actor, and not twice
    res = tmp_path / "results"
    res.mkdir()
    (res / "recipe.json").write_text((run / "recipe.json").read_text())
    full = res / "checkpoint_iter10.pt"
    save(full, load(src))
    full_sha = hashlib.sha256(full.read_bytes()).hexdigest()
    save_actor_only(full, full)
    slim = load(full)
    assert "critic" not in slim and full_sha in slim["note"] and torch.equal(slim["actor"]["w"], actor["w"])
    with pytest.raises(CheckpointError, match="already actor-only"):
        save_actor_only(full, full)


@pytest.mark.fault(
    "impossible_checkpoint_settings",
    fault="`checkpoint_every 0`, `keep_checkpoints 0`, `eval_every < 0`",
    behaviour=("`ValueError` naming the field and the least value at config time (before: a ZeroDivisionError "
               "after a full iteration; `keep 0` kept every checkpoint)"),
)
@pytest.mark.parametrize("field,value", [("checkpoint_every", 0), ("keep_checkpoints", 0), ("eval_every", -1)])
def test_impossible_checkpoint_settings_are_named(field, value):
    from tsl_rl.train import LogConfig  # noqa: PLC0415

    with pytest.raises(ValueError, match=f"LogConfig.{field} must be an integer >= "):
        LogConfig(**{field: value})
    with pytest.raises(ValueError, match="keep must be >= 1"):
        ckpt_io.prune(".", 0)


def test_atomic_writes_get_the_ordinary_file_mode(tmp_path):
    """mkstemp's 0600 would make committed results and checkpoints private to their writer."""
    import os  # noqa: PLC0415

    from tsl_rl.io import atomic_write_text  # noqa: PLC0415

    mask = os.umask(0o022)
    try:
        atomic_write_text(tmp_path / "a.csv", "x\n")
    finally:
        os.umask(mask)
    assert (tmp_path / "a.csv").stat().st_mode & 0o777 == 0o644


def test_snapshot_puts_the_resume_checkpoint_under_snapshots_and_restore_finds_it(tmp_path):
    """scripts/snapshot_run.sh writes a run's small files to results/<x> and its newest full
    checkpoint to snapshots/<x> (replacing the older one); scripts/restore_run.sh seeds a run dir from
    both, finds a checkpoint of an older snapshot in results/<x> itself, and names what is missing."""
    import shutil  # noqa: PLC0415

    repo = tmp_path / "repo"  # the scripts cd to their repository root: a copy of the layout
    for rel in ("scripts/snapshot_run.sh", "scripts/restore_run.sh", "scripts/snapshot_paths.sh",
                "recipes/plot_training.py"):
        (repo / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / rel, repo / rel)
    run = repo / "runs" / "r1"
    (run / "checkpoints").mkdir(parents=True)
    shutil.copy(ROOT / "tests/fixtures/run_rabbit_slope_s1/metrics.csv", run / "metrics.csv")
    (run / "config.json").write_text("{}")
    (run / "e2e_setting.txt").write_text("residual\n")  # an end-to-end run's setting travels too
    for it in (4, 5):
        ckpt_io.save(run / "checkpoints" / f"iter_{it:06d}_ab.pt", {"iteration": it})
    sh = lambda *a: subprocess.run(["bash", *a], cwd=repo, capture_output=True, text=True)  # noqa: E731
    out = sh("scripts/snapshot_run.sh", "runs/r1", "results/x/r1")
    assert out.returncode == 0, out.stderr
    assert sorted(p.name for p in (repo / "snapshots/x/r1").iterdir()) == ["iter_000005_ab.pt",
                                                                           "iter_000005_ab.pt.sha256"]
    assert not list((repo / "results/x/r1").glob("iter_*"))
    assert {"metrics.csv", "config.json", "curves.png", "e2e_setting.txt"} <= {
        p.name for p in (repo / "results/x/r1").iterdir()}
    ckpt_io.save(run / "checkpoints" / "iter_000006_ab.pt", {"iteration": 6})
    assert sh("scripts/snapshot_run.sh", "runs/r1", "./results/x/r1/").returncode == 0  # the same folder, spelt so
    assert sorted(p.name for p in (repo / "snapshots/x/r1").iterdir())[0] == "iter_000006_ab.pt"  # replaced
    out = sh("scripts/restore_run.sh", str(repo / "results/x/r1"), "runs/r2")  # an absolute path too
    assert out.returncode == 0, out.stderr
    assert ckpt_io.load(repo / "runs/r2/checkpoints/iter_000006_ab.pt")["iteration"] == 6
    assert (repo / "runs/r2/metrics.csv").read_bytes() == (run / "metrics.csv").read_bytes()
    assert (repo / "runs/r2/e2e_setting.txt").read_text() == "residual\n"
    shutil.move(repo / "snapshots/x/r1/iter_000006_ab.pt", repo / "results/x/r1")  # an older snapshot's layout
    shutil.move(repo / "snapshots/x/r1/iter_000006_ab.pt.sha256", repo / "results/x/r1")
    assert sh("scripts/restore_run.sh", "results/x/r1", "runs/r3").returncode == 0
    assert (repo / "runs/r3/checkpoints/iter_000006_ab.pt").is_file()
    out = sh("scripts/restore_run.sh", "results/none", "runs/r4")
    assert out.returncode == 2 and "snapshots/none" in out.stderr and "results/none" in out.stderr
