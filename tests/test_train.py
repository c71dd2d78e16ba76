import dataclasses
import math

import pytest
import torch
from torchrl.envs import ExplorationType, set_exploration_type

from envs import make_env
from tests.memory_env import CueEnv
from tsl_rl.policy import ActorCritic, PolicyConfig
from tsl_rl.ppo import PPOConfig
from tsl_rl.train import LogConfig, TrainConfig, train, training_env


class CueFactory:
    def __init__(self, policy):
        self.policy = policy

    def __call__(self):
        return training_env(CueEnv(num_envs=64, horizon=8), self.policy)


def _train_cue(tmp_path, recurrent: bool) -> float:
    policy = PolicyConfig(hidden=32, layers=1, recurrent=recurrent, std_fraction=0.05)
    cfg = TrainConfig(seed=0, iterations=50, steps_per_iter=16, learner_threads=1,
                      ppo=PPOConfig(lr=3e-3, epochs=4, segment_length=16, minibatch_segments=32, gamma=0.9,
                                    target_kl=0.0),
                      policy=policy, log=LogConfig(run_dir=str(tmp_path / f"cue_{recurrent}"), wandb=False,
                                                   progress=False, eval_every=0, checkpoint_every=100))
    r = train(cfg, CueFactory(policy))["reward_mean"]
    print(f"recurrent={recurrent}: final mean reward {r:.3f}")
    return r


def test_lstm_solves_memory_task_and_feedforward_does_not(tmp_path):
    r_lstm = _train_cue(tmp_path, recurrent=True)
    r_ff = _train_cue(tmp_path, recurrent=False)
    # per-step reward: 0 at the cue step, -(a - cue)^2 after; memoryless optimum -7/8 (1 + std^2)
    assert r_lstm > -0.1, r_lstm
    assert r_ff < -0.6, r_ff
    assert not math.isnan(r_lstm)


def test_actor_samples_with_the_configured_fixed_std():
    env = make_env("rabbit", num_worlds=2)
    cfg = PolicyConfig(std_fraction=0.1)
    actor = ActorCritic(cfg, 9, env.action_spec).actor
    tenv = training_env(env, cfg)
    with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
        td = actor(tenv.reset())
    span = torch.tensor(env.cfg.action_high) - torch.tensor(env.cfg.action_low)
    expected = torch.clamp(0.1 * span, min=cfg.min_std)
    assert torch.allclose(td["scale"][0], expected.float(), atol=1e-6)
    low, high = torch.tensor(env.cfg.action_low), torch.tensor(env.cfg.action_high)
    assert torch.all(td["loc"] >= low - 1e-6) and torch.all(td["loc"] <= high + 1e-6)


@pytest.mark.fault(
    "torn_csv_row",
    fault="torn last row of `metrics.csv` / `eval.csv` (a write cut short, e.g. a full disk)",
    behaviour=("the row is dropped when the run dir is opened (fewer fields, a non-numeric iteration, or no "
               "newline at the end), with a warning naming the line; before: `--resume` failed with IndexError"),
    counter="`RuntimeWarning`",
)
def test_torn_last_metrics_row_is_dropped_with_a_warning(tmp_path):
    from tsl_rl.train import _CSV  # noqa: PLC0415

    path = tmp_path / "metrics.csv"
    log = _CSV(path)
    for it in (1, 2, 3):
        log.write({"iteration": it, "loss": 0.5 * it})
    text = path.read_text()
    path.write_text(text[: text.rindex("\n", 0, len(text) - 1) + 2])  # the last row cut to "3"
    with pytest.warns(RuntimeWarning, match="incomplete row"):
        _CSV(path, keep_until=3)
    rows = path.read_text().splitlines()
    assert rows == ["iteration,loss", "1,0.5", "2,1.0"]
    _CSV(path, keep_until=1)
    assert path.read_text().splitlines() == ["iteration,loss", "1,0.5"]
    path.write_text("iteration,loss\n1,0.5\n2,")  # cut after a separator: no newline at the end
    with pytest.warns(RuntimeWarning, match="incomplete row"):
        _CSV(path)
    assert path.read_text().splitlines() == ["iteration,loss", "1,0.5"]


@pytest.mark.fault(
    "diverging_update",
    fault="diverging PPO update (`--train.ppo.lr inf`, `1e6`)",
    behaviour=("a minibatch with a non-finite loss or gradient is skipped (counted as "
               "`nonfinite_steps_skipped`); non-finite weights after the update are rolled back and the run "
               "stops with `FloatingPointError` before that iteration's checkpoint, so the newest checkpoint "
               "stays finite; a critic loss above 1e6 warns; before: NaN weights saved as the newest good "
               "checkpoint, and lr 1e6 exited 0 with loss_critic 9e14"),
    counter="`nonfinite_steps_skipped` in metrics.csv; `RuntimeWarning`",
)
@pytest.mark.parametrize("lr", [float("inf"), 1e6])
def test_a_diverging_update_stops_before_it_is_saved(tmp_path, lr):
    """lr inf: non-finite weights are rolled back and the run stops with a clear error before its
    checkpoint (every checkpoint on disk stays finite); lr 1e6: the runaway critic loss warns."""
    from tsl_rl import checkpoint as ckpt_io  # noqa: PLC0415

    policy = PolicyConfig(hidden=16, layers=1, recurrent=True, std_fraction=0.05)
    cfg = TrainConfig(seed=0, iterations=3, steps_per_iter=8, learner_threads=1,
                      ppo=PPOConfig(lr=lr, epochs=2, segment_length=8, minibatch_segments=32, target_kl=0.0),
                      policy=policy, log=LogConfig(run_dir=str(tmp_path / "run"), wandb=False, progress=False,
                                                   eval_every=0, checkpoint_every=1))
    if lr == float("inf"):
        with pytest.raises(FloatingPointError, match="non-finite weights"):
            train(cfg, CueFactory(policy))
    else:
        with pytest.warns(RuntimeWarning, match="critic loss"):
            try:
                train(cfg, CueFactory(policy))
            except FloatingPointError:
                pass  # huge steps may also end non-finite: then it stopped as above
    for p in (tmp_path / "run" / "checkpoints").glob("iter_*.pt"):
        ck = ckpt_io.load(p)
        for part in ("actor", "critic"):
            for k, v in ck[part].items():
                assert torch.isfinite(v).all(), (p, part, k)


@pytest.mark.fault(
    "run_dir_lock",
    fault="two trainings in one run dir",
    behaviour=('`<run_dir>/.lock` ("host pid") is held for the life of a run; a second run into the dir is '
               "refused with `RunDirLocked` naming the live pid before anything is written; a lock whose "
               "process is gone (same host) is taken over with a warning; another host's lock is refused "
               "(delete it if that run is over); before: both exited 0 and metrics.csv held every iteration "
               "twice"),
    counter="`RuntimeWarning` on a stale lock",
)
def test_a_run_dir_is_locked_while_its_run_lives(tmp_path):
    import socket  # noqa: PLC0415
    import subprocess  # noqa: PLC0415
    import sys  # noqa: PLC0415

    from tsl_rl.io import RunDirLocked  # noqa: PLC0415

    policy = PolicyConfig(hidden=16, layers=1, recurrent=True, std_fraction=0.05)
    cfg = TrainConfig(seed=0, iterations=1, steps_per_iter=8, learner_threads=1, policy=policy,
                      ppo=PPOConfig(epochs=1, segment_length=8, minibatch_segments=32),
                      log=LogConfig(run_dir=str(tmp_path / "run"), wandb=False, progress=False, eval_every=0))
    lock = tmp_path / "run" / ".lock"
    lock.parent.mkdir()
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        lock.write_text(f"{socket.gethostname()} {live.pid}")  # a live run holds the dir
        with pytest.raises(RunDirLocked, match=f"pid {live.pid}"):
            train(cfg, CueFactory(policy))
        assert not (tmp_path / "run" / "metrics.csv").exists()  # refused before writing anything
    finally:
        live.kill()
        live.wait()
    with pytest.warns(RuntimeWarning, match="taking over the lock"):  # its process is gone: stale
        train(cfg, CueFactory(policy))
    assert not lock.exists() and (tmp_path / "run" / "metrics.csv").exists()  # released at the end
    lock.write_text("another-host 1")
    with pytest.raises(RunDirLocked, match="another-host"):
        train(cfg, CueFactory(policy))


def _tiny_cfg(run_dir, iterations=1, **log):
    policy = PolicyConfig(hidden=16, layers=1, recurrent=True, std_fraction=0.05)
    return TrainConfig(seed=0, iterations=iterations, steps_per_iter=8, learner_threads=1, policy=policy,
                       ppo=PPOConfig(epochs=1, segment_length=8, minibatch_segments=32),
                       log=LogConfig(run_dir=str(run_dir), wandb=False, progress=False, eval_every=0,
                                     checkpoint_every=1, **log))


@pytest.mark.fault(
    "used_run_dir",
    fault=("a fresh run into a run dir that holds another run (metrics.csv, eval.csv or checkpoints), e.g. "
           "a re-submitted sweep job"),
    behaviour=("refused with `RunDirNotEmpty` before anything is written, naming the three ways on: `--resume "
               "RUN_DIR`, `--resume auto` (continue when the dir holds a checkpoint, else start) or "
               "`--train.log.overwrite` (delete the old run's files first); cluster jobs (`cluster/submit.py`, "
               "the Slurm and KubeRay templates) run with `--resume auto`; before: the runs' metrics mixed and "
               "the new run overwrote and pruned the old one's checkpoints"),
    counter="the exception",
)
def test_a_fresh_run_into_a_used_run_dir_is_refused_unless_resumed_or_overwritten(tmp_path):
    import dataclasses  # noqa: PLC0415

    from tsl_rl.train import RunDirNotEmpty  # noqa: PLC0415

    run = tmp_path / "run"
    cfg = _tiny_cfg(run, 2)
    train(cfg, CueFactory(cfg.policy))
    before = (run / "metrics.csv").read_text()
    with pytest.raises(RunDirNotEmpty, match="already holds a run"):
        train(cfg, CueFactory(cfg.policy))
    assert (run / "metrics.csv").read_text() == before  # nothing touched
    longer = dataclasses.replace(cfg, iterations=3)
    assert train(longer, CueFactory(cfg.policy), resume="auto")["iteration"] == 3  # continues it
    assert [ln.split(",")[0] for ln in (run / "metrics.csv").read_text().splitlines()[1:]] != []
    train(dataclasses.replace(cfg, log=dataclasses.replace(cfg.log, overwrite=True)), CueFactory(cfg.policy))
    rows = (run / "metrics.csv").read_text().splitlines()
    assert len(rows) == 3  # header + the new run's 2 iterations: the old run was deleted
    names = sorted(p.name for p in (run / "checkpoints").glob("iter_*.pt"))
    ids = {n.split("_")[2] for n in names}
    assert len(ids) == 1 and len(names) == 2, names  # only the new run's checkpoints remain
    fresh = tmp_path / "fresh"  # auto into an empty dir starts a run
    assert train(_tiny_cfg(fresh), CueFactory(cfg.policy), resume="auto")["iteration"] == 1


@pytest.mark.fault(
    "foreign_checkpoints",
    fault="checkpoints of two runs in one dir",
    behaviour=("each run has a run id (in every checkpoint and its name, `iter_<it>_<id>.pt`); pruning deletes "
               "only the run's own"),
)
def test_pruning_deletes_only_this_runs_checkpoints(tmp_path):
    import dataclasses  # noqa: PLC0415

    from tsl_rl import checkpoint as ckpt_io  # noqa: PLC0415

    run = tmp_path / "run"
    cfg = _tiny_cfg(run, 2, keep_checkpoints=1)
    train(cfg, CueFactory(cfg.policy))
    (own,) = (run / "checkpoints").glob("iter_*.pt")
    ck = ckpt_io.load(own)
    run_id = ck["run_id"]
    assert own.name == f"iter_000002_{run_id}.pt"
    import tsl_rl  # noqa: PLC0415

    assert ck["tsl_rl_version"] == tsl_rl.__version__ != "unknown"  # the installed project's version
    foreign = run / "checkpoints" / "iter_000001_deadbeef.pt"
    ckpt_io.save(foreign, {"iteration": 1})  # another run's checkpoint, copied in by hand
    train(dataclasses.replace(cfg, iterations=4), CueFactory(cfg.policy), resume=str(run))
    names = sorted(p.name for p in (run / "checkpoints").glob("iter_*.pt"))
    assert names == [foreign.name, f"iter_000004_{run_id}.pt"], names


@pytest.mark.fault(
    "resume_changed_config",
    fault="`--resume` with changed settings (gamma, std, num_worlds ...)",
    behaviour=("the run's TrainConfig and recipe (env settings) come from the checkpoint; a changed key is "
               "refused with `ResumeConfigChanged` listing `key: old -> new` unless it is free (`RESUME_FREE`: "
               "iterations, logging, threads, Ray address) or named in `--train.allow-change KEY`; allowed "
               "changes are recorded in `config_history.jsonl` (one entry per start and resume); a refused or "
               "failed resume (e.g. pointed at a dir without checkpoints) writes nothing into the dir; before: "
               "accepted silently and config.json / recipe.json rewritten"),
    counter="`config_history.jsonl`",
)
def test_resume_reads_the_runs_config_and_refuses_changes_unless_allowed(tmp_path):
    import dataclasses  # noqa: PLC0415
    import json  # noqa: PLC0415

    from tsl_rl.train import ResumeConfigChanged  # noqa: PLC0415

    run = tmp_path / "run"
    cfg = _tiny_cfg(run, 1)
    train(cfg, CueFactory(cfg.policy), recipe={"num_worlds": 64})
    config_before = (run / "config.json").read_text()
    changed = dataclasses.replace(cfg, iterations=2, ppo=dataclasses.replace(cfg.ppo, gamma=0.9))
    with pytest.raises(ResumeConfigChanged, match=r"ppo\.gamma: 0\.99 -> 0\.9"):
        train(changed, CueFactory(cfg.policy), resume=str(run), recipe={"num_worlds": 64})
    with pytest.raises(ResumeConfigChanged, match=r"recipe\.num_worlds: 64 -> 8"):
        train(dataclasses.replace(cfg, iterations=2), CueFactory(cfg.policy), resume=str(run),
              recipe={"num_worlds": 8})
    assert (run / "config.json").read_text() == config_before  # a refused resume writes nothing
    allowed = dataclasses.replace(changed, allow_change=("ppo.gamma",))
    assert train(allowed, CueFactory(cfg.policy), resume=str(run), recipe={"num_worlds": 64})["iteration"] == 2
    history = [json.loads(ln) for ln in (run / "config_history.jsonl").read_text().splitlines()]
    assert [h["event"] for h in history] == ["start", "resume"]
    assert history[1]["changes"]["ppo.gamma"] == [0.99, 0.9] and history[1]["iteration"] == 1
    assert json.loads((run / "config.json").read_text())["ppo"]["gamma"] == 0.9
    # a field added to the code since the run started (absent from its checkpoint): recorded, not refused
    train(dataclasses.replace(allowed, iterations=3), CueFactory(cfg.policy), resume=str(run),
          recipe={"num_worlds": 64, "new_field": 0.0})
    history = [json.loads(ln) for ln in (run / "config_history.jsonl").read_text().splitlines()]
    assert history[-1]["changes"]["recipe.new_field"] == ["<absent>", 0.0]
    with pytest.raises(Exception, match="no checkpoints"):  # a resume of a dir that is no run
        train(cfg, CueFactory(cfg.policy), resume=str(tmp_path / "nothing"))
    assert not (tmp_path / "nothing").exists()


def test_an_allowed_change_of_the_fixed_std_takes_effect_on_resume(tmp_path):
    """The checkpoint holds the actor's fixed log-std; a resume with another (allowed) std_fraction
    collects and saves with the new one, and the run's own std is kept when it is unchanged."""
    import dataclasses  # noqa: PLC0415
    import math  # noqa: PLC0415

    import torch  # noqa: PLC0415

    from tsl_rl import checkpoint as ckpt_io  # noqa: PLC0415

    def saved_log_std(run, it):
        ck = ckpt_io.load(next((run / "checkpoints").glob(f"iter_{it:06d}_*.pt")))
        return next(v for k, v in ck["actor"].items() if k.endswith("state_independent_scale"))

    run = tmp_path / "run"
    cfg = _tiny_cfg(run, 1)  # std_fraction 0.05
    train(cfg, CueFactory(cfg.policy))
    path = next((run / "checkpoints").glob("iter_000001_*.pt"))
    ck = ckpt_io.load(path)  # a checkpoint whose std is not its config's (an allowed change under older code)
    key = next(k for k in ck["actor"] if k.endswith("state_independent_scale"))
    ck["actor"][key] = ck["actor"][key] + 0.1
    ckpt_io.save(path, ck)
    before = saved_log_std(run, 1)
    train(dataclasses.replace(cfg, iterations=2), CueFactory(cfg.policy), resume=str(run))
    assert torch.equal(saved_log_std(run, 2), before)  # no std change on this resume: the checkpoint's std
    halved = dataclasses.replace(cfg.policy, std_fraction=0.025)
    train(dataclasses.replace(cfg, iterations=3, policy=halved, allow_change=("policy.std_fraction",)),
          CueFactory(halved), resume=str(run))
    after = saved_log_std(run, 3)
    # the new config's std: half the original config's (before is that + 0.1)
    assert torch.allclose(after - (before - 0.1), torch.full_like(before, math.log(0.5)), atol=1e-6), (before, after)
    rows = (run / "metrics.csv").read_text().splitlines()
    col = rows[0].split(",").index("log_std")
    assert abs(float(rows[-1].split(",")[col]) - float(after.mean())) < 1e-6  # collected with the new std


def test_a_scheduled_std_decays_by_iteration_and_resumes_exactly(tmp_path):
    """PolicyConfig.std_fraction_final: the fixed std falls linearly from std_anneal_start to the
    last iteration (metrics.csv log_std per iteration), and a run resumed mid-schedule ends with
    the uninterrupted run's weights (as lr's, the schedule follows the run's length: a run extended
    with more iterations is another schedule); a rising 'decay' is refused by name."""
    import dataclasses  # noqa: PLC0415
    import math  # noqa: PLC0415
    import shutil  # noqa: PLC0415

    import torch  # noqa: PLC0415

    from tsl_rl import checkpoint as ckpt_io  # noqa: PLC0415

    def sched(run, iterations):
        cfg = _tiny_cfg(run, iterations)
        policy = dataclasses.replace(cfg.policy, std_fraction_final=0.025, std_anneal_start=1)
        return dataclasses.replace(cfg, policy=policy)

    full, cut = tmp_path / "full", tmp_path / "cut"
    cfg = sched(full, 3)
    assert [cfg.policy.std_fraction_at(i, 3) for i in (1, 2, 3)] == pytest.approx([0.05, 0.0375, 0.025])
    train(cfg, CueFactory(cfg.policy))
    rows = (full / "metrics.csv").read_text().splitlines()
    col = rows[0].split(",").index("log_std")
    logged = [float(r.split(",")[col]) for r in rows[1:]]
    assert logged[0] - logged[2] == pytest.approx(math.log(2), abs=1e-5), logged  # half the std at the end
    assert logged[0] > logged[1] > logged[2]
    shutil.copytree(full, cut)  # the same run, resumed from its iteration-2 checkpoint
    for p in (cut / "checkpoints").glob("iter_000003_*"):
        p.unlink()
    train(sched(cut, 3), CueFactory(cfg.policy), resume=str(cut))
    a, b = (ckpt_io.load(next((r / "checkpoints").glob("iter_000003_*.pt"))) for r in (full, cut))
    for key in ("actor", "critic"):
        assert all(torch.equal(a[key][k], b[key][k]) for k in a[key]), key
    with pytest.raises(ValueError, match=r"std_fraction_final must be <= std_fraction \(0.05\)"):
        dataclasses.replace(cfg.policy, std_fraction_final=0.1)


@pytest.mark.fault(
    "stale_temp_files",
    fault=("temporary files of interrupted writes (`.<name>.<random>.tmp`, and older checkpoint temporaries "
           "`.iter_*.pt.<random>`)"),
    behaviour="deleted when a run takes the run dir's lock",
)
def test_stale_temp_files_of_interrupted_writes_are_removed(tmp_path):
    from tsl_rl.io import remove_stale_temps  # noqa: PLC0415

    run = tmp_path / "run"
    cfg = _tiny_cfg(run, 1)
    (run / "checkpoints").mkdir(parents=True)
    stale = [run / "checkpoints" / ".iter_000005.pt.k2j3h4", run / "checkpoints" / ".iter_000005.pt.abc.tmp",
             run / ".metrics.csv.x1y2.tmp"]
    for p in stale:
        p.write_bytes(b"partial")
    keep = run / "checkpoints" / "notes.txt"
    keep.write_text("mine")
    train(cfg, CueFactory(cfg.policy))
    assert not any(p.exists() for p in stale) and keep.exists()
    assert remove_stale_temps(tmp_path / "missing") == []


@pytest.mark.fault(
    "sigterm",
    fault="SIGTERM (Slurm / Kubernetes preemption)",
    behaviour=("the running iteration finishes, is checkpointed, and the process exits with status 143 and a "
               "message naming `--resume`; the resumed run (`--resume auto`) ends with weights bit-identical to "
               "an uninterrupted run's. An iteration must fit in the scheduler's grace period (Slurm's "
               "KillWait, 30 s by default; a Digit iteration of 8 worlds x 150 steps takes ~30-60 s here: raise "
               "the grace time)"),
    counter="exit status 143",
)
def test_sigterm_checkpoints_the_iteration_and_the_resume_is_bit_identical(tmp_path):
    """A SIGTERM (cluster preemption) mid-run: the run checkpoints the iteration it was in, exits
    143, and `resume="auto"` then ends with the same weights as an uninterrupted run."""
    import os  # noqa: PLC0415
    import signal  # noqa: PLC0415
    import subprocess  # noqa: PLC0415
    import sys  # noqa: PLC0415
    import time  # noqa: PLC0415
    from pathlib import Path  # noqa: PLC0415

    from tsl_rl import checkpoint as ckpt_io  # noqa: PLC0415

    script = f"""
import sys
sys.path.insert(0, {str(Path(__file__).resolve().parents[1])!r})
from tests.test_train import CueFactory, _tiny_cfg
from tsl_rl.train import train
cfg = _tiny_cfg(sys.argv[1], 40)
train(cfg, CueFactory(cfg.policy), resume="auto")
"""
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    cut, full = tmp_path / "cut", tmp_path / "full"
    proc = subprocess.Popen([sys.executable, "-c", script, str(cut)], env=env, stderr=subprocess.PIPE)
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        if (cut / "metrics.csv").exists() and (cut / "metrics.csv").read_text().count("\n") >= 4:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    err = proc.communicate(timeout=120)[1].decode()
    assert proc.returncode == 143, err[-2000:]
    assert "SIGTERM: stopped after iteration" in err
    _, ck = ckpt_io.load_latest_good(cut / "checkpoints")
    rows = (cut / "metrics.csv").read_text().splitlines()
    assert 3 <= ck["iteration"] < 40 and len(rows) - 1 == ck["iteration"]  # nothing lost, nothing extra
    for run in (cut, full):
        res = subprocess.run([sys.executable, "-c", script, str(run)], env=env, capture_output=True, timeout=300)
        assert res.returncode == 0, res.stderr.decode()[-2000:]
    a = ckpt_io.load_latest_good(cut / "checkpoints")[1]
    b = ckpt_io.load_latest_good(full / "checkpoints")[1]
    assert a["iteration"] == b["iteration"] == 40
    for part in ("actor", "critic"):
        for k in b[part]:
            assert torch.equal(a[part][k], b[part][k]), (part, k)


def _final_weights(run) -> dict:
    from tsl_rl import checkpoint as ckpt_io  # noqa: PLC0415

    ck = ckpt_io.load_latest_good(run / "checkpoints")[1]
    return {**{f"a.{k}": v for k, v in ck["actor"].items()}, **{f"c.{k}": v for k, v in ck["critic"].items()}}


def test_a_learner_on_copies_of_the_networks_trains_like_the_shared_one(tmp_path, monkeypatch):
    """The GPU learner's path (train copies, publish their weights and normalizer statistics to the
    collectors' networks after each update), run on the CPU: 3 iterations end bit-identical to the
    path every CPU run takes, where the learner trains the collectors' networks themselves."""
    import tsl_rl.train as train_mod  # noqa: PLC0415

    cfg = _tiny_cfg(tmp_path / "shared", 3)
    train(cfg, CueFactory(cfg.policy))
    shared = _final_weights(tmp_path / "shared")

    class CopyingLearner(train_mod.Learner):
        def __init__(self, ac, device="cpu"):
            super().__init__(ac, device, separate=True)
            assert self.l_ac is not ac and self.l_ac.actor is not ac.actor and self.l_ac.critic is not ac.critic

    monkeypatch.setattr(train_mod, "Learner", CopyingLearner)
    copy_cfg = _tiny_cfg(tmp_path / "copies", 3)
    train(copy_cfg, CueFactory(copy_cfg.policy))
    copies = _final_weights(tmp_path / "copies")
    assert shared.keys() == copies.keys()
    assert any("running" in k or "mean" in k for k in shared), "the normalizer statistics are in the weights"
    for k in shared:
        assert torch.equal(shared[k], copies[k]), k


def test_a_learner_device_is_checked_at_config_time():
    with pytest.raises(ValueError, match="'tpu'"):
        TrainConfig(device="tpu")
    with pytest.raises(ValueError, match="'bogus:x'"):
        TrainConfig(device="bogus:x")
    if not torch.cuda.is_available():
        from tsl_rl.train import Learner  # noqa: PLC0415

        ac = ActorCritic(PolicyConfig(hidden=8, layers=1), 3, make_env("rabbit").action_spec)
        with pytest.raises(ValueError, match="no CUDA device"):
            Learner(ac, "cuda")


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")
def test_cuda_learner_trains_and_its_checkpoint_loads_on_the_cpu(tmp_path):
    """The learner on the GPU, collection on the CPU: the run trains, its checkpoint loads with
    map_location cpu and resumes, and the CPU run's first update agrees to float tolerance."""
    from tsl_rl import checkpoint as ckpt_io  # noqa: PLC0415

    cpu_cfg = _tiny_cfg(tmp_path / "cpu", 2)
    cpu = train(cpu_cfg, CueFactory(cpu_cfg.policy))
    import dataclasses  # noqa: PLC0415

    gpu_cfg = dataclasses.replace(_tiny_cfg(tmp_path / "gpu", 2), device="cuda")
    gpu = train(gpu_cfg, CueFactory(gpu_cfg.policy))
    assert math.isfinite(gpu["loss_critic"]) and abs(gpu["reward_mean"] - cpu["reward_mean"]) < 0.05
    ck = ckpt_io.load_latest_good(tmp_path / "gpu" / "checkpoints")[1]
    assert all(v.device.type == "cpu" for v in ck["actor"].values())
    a, b = _final_weights(tmp_path / "cpu"), _final_weights(tmp_path / "gpu")
    assert max(float((a[k].float() - b[k].float()).abs().max()) for k in a) < 1e-3
    more = dataclasses.replace(gpu_cfg, iterations=3)
    assert train(more, CueFactory(more.policy), resume=str(tmp_path / "gpu"))["iteration"] == 3


def test_tensorboard_logs_the_scalars_at_step_samples_and_continues_on_resume(tmp_path):
    pytest.importorskip("tensorboard")
    import dataclasses  # noqa: PLC0415

    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator  # noqa: PLC0415

    run = tmp_path / "run"
    cfg = _tiny_cfg(run, 2, tensorboard=True)
    train(cfg, CueFactory(cfg.policy))
    train(dataclasses.replace(cfg, iterations=3), CueFactory(cfg.policy), resume="auto")
    steps = []
    for events in sorted((run / "tensorboard").rglob("events.out.tfevents.*")):
        acc = EventAccumulator(str(events))
        acc.Reload()
        assert "train/reward_mean" in acc.Tags()["scalars"]
        steps += [e.step for e in acc.Scalars("train/reward_mean")]
    assert steps == [512, 1024, 1536]  # 64 worlds x 8 steps per iteration, once each


def test_gradient_noise_estimates_recover_a_known_noise_scale():
    """tsl_rl.ppo.gradient_noise on synthetic minibatch gradients g_i = G + noise of per-sample
    covariance sigma^2 I over B_small samples: the estimates of |G|^2 and tr(S) come back within
    a few percent, so B_simple = tr(S) / |G|^2 = sigma^2 / a^2 (here 400 samples)."""
    from tsl_rl.ppo import gradient_noise  # noqa: PLC0415

    gen = torch.Generator().manual_seed(0)
    d, a, sigma, b_small, n = 20_000, 0.05, 1.0, 200, 8
    G = torch.full((d,), a)
    grads = [(G + torch.randn(d, generator=gen) * sigma / b_small**0.5, b_small) for _ in range(n)]
    est = gradient_noise(grads)
    assert abs(est["grad_sq_est"] / (d * a * a) - 1) < 0.05
    assert abs(est["grad_trace_cov_est"] / (d * sigma**2) - 1) < 0.05
    assert abs(est["grad_trace_cov_est"] / est["grad_sq_est"] / (sigma**2 / a**2) - 1) < 0.1
    # a short last minibatch is left out; fewer than 2 minibatches give nan
    assert gradient_noise(grads + [(G, 7)]) == est
    assert all(v != v for v in gradient_noise(grads[:1]).values())


@pytest.mark.fault(
    "best_actor_after_checkpoint",
    fault="a run stopped between an evaluation that set a new best and that iteration's checkpoint",
    behaviour=("`best_actor.pt` (the actor of the best periodic evaluation; written atomically with "
               "`best_actor.json` naming its iteration) from an iteration after the checkpoint a resume starts "
               "from is deleted, and the redone iteration writes it again, identical; the best so far is read back "
               "from eval.csv, so a resume picks the same actor as an uninterrupted run"),
    counter="-",
)
def test_the_best_periodic_evaluation_keeps_its_actor_across_resumes(tmp_path):
    """With rank_eval, <run_dir>/best_actor.pt is the actor of the best evaluation so far (fewest
    falls, then the lowest RMSE; a tie keeps the earlier), actor only, with best_actor.json naming
    it. A resume reads the best from eval.csv and goes on with the same choice; a best written
    after the resumed checkpoint is dropped and redone."""
    import json  # noqa: PLC0415

    from tsl_rl import checkpoint as ckpt_io  # noqa: PLC0415

    # (falls, rmse) of the evaluations at iterations 1, 2, ...: the best is iteration 3
    scores = [(1, 0.5), (0, 0.9), (0, 0.4), (0, 0.6), (0, 0.4), (0, 0.3)]

    def run(iterations, resume=None):
        seen = iter(scores[(resume or 0):])

        def eval_fn(actor):
            falls, rmse = next(seen)
            return {"falls": falls, "rmse": rmse}

        cfg = dataclasses.replace(_tiny_cfg(tmp_path / "run", iterations), log=dataclasses.replace(
            _tiny_cfg(tmp_path / "run").log, eval_every=1, keep_checkpoints=10))
        train(cfg, CueFactory(cfg.policy), eval_fn, resume=str(tmp_path / "run") if resume else None,
              rank_eval=lambda ev: (ev["falls"], ev["rmse"]))

    def actor_of(path):
        return ckpt_io.load(path)["actor"]

    def ckpt(it):
        return next((tmp_path / "run" / "checkpoints").glob(f"iter_{it:06d}_*.pt"))

    run(4)
    meta = json.loads((tmp_path / "run" / "best_actor.json").read_text())
    assert (meta["iteration"], meta["eval"]["rmse"]) == (3, 0.4)
    best = ckpt_io.load(tmp_path / "run" / "best_actor.pt")
    assert "critic" not in best and "optim" not in best and best["iteration"] == 3
    assert all(torch.equal(v, actor_of(ckpt(3))[k]) for k, v in best["actor"].items())
    # resumed from iteration 4: 5 ties the best (kept: 3), 6 beats it
    run(5, resume=4)
    assert json.loads((tmp_path / "run" / "best_actor.json").read_text())["iteration"] == 3
    run(6, resume=5)
    assert json.loads((tmp_path / "run" / "best_actor.json").read_text())["iteration"] == 6
    # a best after the checkpoint a resume starts from is dropped, then redone identically
    redone = actor_of(tmp_path / "run" / "best_actor.pt")
    last = ckpt(6)
    ckpt_io.digest_path(last).unlink(missing_ok=True)
    last.unlink()
    run(6, resume=5)
    assert json.loads((tmp_path / "run" / "best_actor.json").read_text())["iteration"] == 6
    assert all(torch.equal(v, redone[k]) for k, v in actor_of(tmp_path / "run" / "best_actor.pt").items())
