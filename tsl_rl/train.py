"""collect -> update -> log -> evaluate -> checkpoint, for any TorchRL env with an "observation"
key and a bounded continuous action.

`train(cfg, env_fn, eval_fn)`: env_fn builds the (transformed) training env — it must carry
InitTracker and the policy's recurrent-state primers (see `training_env`); eval_fn(actor)
returns a dict of evaluation metrics, plus optional "table/<name>" (list of row dicts) and
"video/<name>" (uint8 frames (T, H, W, 3)) entries, which go to W&B only (not eval.csv). A run
directory holds config.json, metrics.csv (every scalar of every iteration), eval.csv,
checkpoints/ (atomic, every `checkpoint_every` iterations and at the end), videos/ and the offline
W&B run; with `rank_eval` (an order of evaluation rows, lowest best) also best_actor.pt, the actor
of the best periodic evaluation so far (best_actor.json says which). `resume=RUN_DIR` continues exactly: batches
depend only on weights and the per-iteration seed, and the torch RNG state is checkpointed.

A run dir belongs to one run:
- it is locked while the run lives (tsl_rl.io.RunDirLock);
- a fresh run into a dir that holds another run's files is refused unless `log.overwrite`
  (which deletes them) or `resume="auto"` (resume when the dir holds a checkpoint, else start);
- each run has a run id, in its checkpoints' names and contents; pruning deletes only its own;
- a resume reads the run's config and recipe from the checkpoint, validated before anything in the
  dir is written; a changed key is refused unless RESUME_FREE or named in `allow_change`, and
  every start and resume, with its changes, is appended to config_history.jsonl;
- SIGTERM (a cluster's preemption) finishes the running iteration, checkpoints it and raises
  Preempted (exit status 143); `resume="auto"` continues it.
"""

import copy
import csv
import dataclasses
import io
import json
import os
import re
import shutil
import signal
import sys
import time
import uuid
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from torchrl.envs import Compose, InitTracker, RewardSum, TransformedEnv

import tsl_rl
from tsl_rl import checkpoint as ckpt_io
from tsl_rl.collect import CollectorConfig, check_workers, make_collector, seed_collector
from tsl_rl.io import RunDirLock, atomic_write, atomic_write_text, remove_stale_temps
from tsl_rl.policy import ActorCritic, PolicyConfig
from tsl_rl.ppo import PPO, PPOConfig


@dataclass(frozen=True)
class LogConfig:
    """Outputs of a run."""

    run_dir: str = "runs/default"
    wandb: bool = True  # through torchrl's WandbLogger; offline unless wandb_online
    wandb_online: bool = False
    wandb_project: str = "tsl-rl"
    # the same scalars (train/*, eval/*) through torchrl's TensorboardLogger into <run_dir>/tensorboard,
    # step = samples (needs the `tensorboard` package: the tensorboard extra)
    tensorboard: bool = False
    checkpoint_every: int = 5  # iterations
    keep_checkpoints: int = 3
    eval_every: int = 10  # iterations; 0 disables periodic evaluation
    progress: bool = True  # tqdm bar
    overwrite: bool = False  # a fresh run into a run dir that holds another run's files deletes them (else refused)

    def __post_init__(self):
        for name, least in (("checkpoint_every", 1), ("keep_checkpoints", 1), ("eval_every", 0)):
            value = getattr(self, name)
            if not isinstance(value, int) or value < least:
                raise ValueError(f"LogConfig.{name} must be an integer >= {least}, got {value!r}")


@dataclass(frozen=True)
class TrainConfig:
    """A training run (composed: PPO, policy, collector, logging)."""

    seed: int = 0
    iterations: int = 100
    steps_per_iter: int = 300  # HL steps per env row per batch (300 = one TaskSpaceEnv episode)
    threads: int = 1  # torch threads while collecting (batch-1 LSTM steps: more threads hurt)
    learner_threads: int = 1  # torch threads during the PPO update (2 thrash when the 2nd vCPU is busy)
    collector_restarts: int = 2  # a failed collection (dead worker) is retried on a new collector
    # the learner's device ("cpu", "cuda", "cuda:1" ...); collection stays on the CPU. On another
    # device than "cpu" the learner trains copies of the networks there and the collectors' CPU
    # networks get its weights after every update (results then differ from a CPU run at float level)
    device: str = "cpu"
    ppo: PPOConfig = field(default_factory=PPOConfig)
    policy: PolicyConfig = field(default_factory=PolicyConfig)
    collector: CollectorConfig = field(default_factory=CollectorConfig)
    log: LogConfig = field(default_factory=LogConfig)
    # config keys (dotted, as in config.json: "ppo.lr", "policy.std_fraction", "recipe.num_worlds")
    # a resume may change; every other change is refused (RESUME_FREE keys always may)
    allow_change: tuple[str, ...] = ()

    def __post_init__(self):
        if self.collector_restarts < 0:
            raise ValueError(f"collector_restarts must be >= 0, got {self.collector_restarts}")
        if self.iterations < 1 or self.steps_per_iter < 1:
            raise ValueError(f"iterations and steps_per_iter must be >= 1, got {self.iterations}, "
                             f"{self.steps_per_iter}")
        try:
            dev = torch.device(self.device)
        except (RuntimeError, TypeError) as e:
            raise ValueError(f"device must be a torch device such as 'cpu' or 'cuda', got {self.device!r}") from e
        if dev.type not in ("cpu", "cuda"):
            raise ValueError(f"device must be 'cpu' or a 'cuda' device for the learner, got {self.device!r}")


class Learner:
    """Where the PPO update runs. On the CPU the learner trains the collectors' networks
    themselves (`separate` False: the path every committed run took). Otherwise it trains copies
    on `device`: batches go there, and after each update the CPU networks, which the collectors
    and the periodic evaluation use, get the copies' weights and normalizer statistics."""

    def __init__(self, ac: ActorCritic, device: str = "cpu", separate: bool | None = None):
        self.device = torch.device(device)
        if self.device.type == "cuda" and not torch.cuda.is_available():
            raise ValueError(f"TrainConfig.device {device!r}: torch sees no CUDA device here "
                             f"(torch {torch.__version__}); use --train.device cpu")
        self.separate = self.device.type != "cpu" if separate is None else separate
        self.ac = ac  # the collectors' (CPU) networks
        self.l_ac = copy.deepcopy(ac).to(self.device) if self.separate else ac  # the ones the PPO update trains

    def batch(self, data):
        """`data` on the learner's device."""
        return data.to(self.device) if self.separate else data

    def set_std_fraction(self, fraction: float) -> None:
        """The fixed exploration std of the collectors' and the learner's actor (ActorCritic.set_std_fraction)."""
        for net in {id(n): n for n in (self.ac, self.l_ac)}.values():
            net.set_std_fraction(fraction)

    def publish(self) -> None:
        """Copy the learner's weights and buffers (normalizer statistics) to the CPU networks."""
        if self.separate:
            with torch.no_grad():
                for src, dst in ((self.l_ac.actor, self.ac.actor), (self.l_ac.critic, self.ac.critic)):
                    dst.load_state_dict({k: v.detach().to("cpu") for k, v in src.state_dict().items()})


def training_env(base_env, policy_cfg: PolicyConfig):
    """base_env + InitTracker + RewardSum + recurrent-state primers for policy_cfg's networks."""
    env = TransformedEnv(base_env, Compose(InitTracker(), RewardSum()))
    prim = ActorCritic(policy_cfg, base_env.observation_spec["observation"].shape[-1], base_env.action_spec).primers()
    if prim is not None and len(prim) > 0:
        env.append_transform(prim)
    return env


class TrainingEnvFactory:
    """Picklable factory of a training env: `env_factory()` (a picklable callable that builds the
    base env, e.g. `envs.EnvFactory(name, **overrides)`) + training_env's transforms for
    policy_cfg, for collectors' worker processes and Ray actors. `.base` is env_factory."""

    def __init__(self, env_factory, policy_cfg: PolicyConfig):
        if not callable(env_factory):
            raise TypeError(f"env_factory must be a callable that builds the base env, got {env_factory!r}")
        self.base, self.policy_cfg = env_factory, policy_cfg

    def __call__(self):
        return training_env(self.base(), self.policy_cfg)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _as_dict(obj):
    """dataclasses.asdict, except that the fields of a dataclass whose class is marked `PART` (the
    parts env configs are composed of, envs/config.py) stand in place of the part."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        out = {}
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if getattr(type(value), "PART", False):
                out.update(_as_dict(value))
            else:
                out[f.name] = _as_dict(value)
        return out
    if isinstance(obj, (list, tuple)):
        return [_as_dict(x) for x in obj]
    if isinstance(obj, dict):
        return {k: _as_dict(v) for k, v in obj.items()}
    return obj


def config_to_dict(cfg) -> dict:
    """Nested dataclass -> JSON-able dict (parts flattened into their config)."""
    return json.loads(json.dumps(_as_dict(cfg), default=str))


class _CSV:
    """Append rows of scalars; the header is fixed by the first row written to a new file.
    Rows of iterations after `keep_until` (a resumed checkpoint) are dropped on open, and so is
    an incomplete row (a write cut short, e.g. by a full disk), with a warning."""

    def __init__(self, path: Path, keep_until: int | None = None):
        self.path, self.fields = path, None
        if path.exists():
            text = path.read_text()
            rows = list(csv.reader(io.StringIO(text)))
            self.fields = rows[0] if rows else None
            if not self.fields:
                return
            cut = len(rows) > 1 and not text.endswith("\n")  # the last row's write did not finish
            col = self.fields.index("iteration") if "iteration" in self.fields else None
            kept, torn = [rows[0]], []
            for line, r in enumerate(rows[1:], start=2):
                if not r:
                    continue
                if (len(r) != len(self.fields) or (col is not None and not _is_number(r[col]))
                        or (cut and line == len(rows))):
                    torn.append(line)
                elif keep_until is None or col is None or float(r[col]) <= keep_until:
                    kept.append(r)
            if torn:
                warnings.warn(f"{path}: dropped {len(torn)} incomplete row(s) at line(s) {torn} "
                              f"(a write cut short)", RuntimeWarning, stacklevel=2)
            if len(kept) != len(rows):
                buf = io.StringIO()
                csv.writer(buf).writerows(kept)
                atomic_write_text(path, buf.getvalue())

    def write(self, row: dict) -> None:
        new = self.fields is None
        if new:
            self.fields = list(row)
        elif extra := [k for k in row if k not in self.fields]:  # a new scalar (e.g. after a resume
            with self.path.open() as f:                          # with newer code): widen the header
                old = list(csv.DictReader(f))
            self.fields = self.fields + extra
            buf = io.StringIO()
            w = csv.DictWriter(buf, fieldnames=self.fields)
            w.writeheader()
            w.writerows(old)
            atomic_write_text(self.path, buf.getvalue())
        with self.path.open("a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=self.fields, extrasaction="ignore")
            if new:
                w.writeheader()
            w.writerow(row)


def batch_metrics(data) -> dict:
    """Scalars from a collected batch [rows, T]: episodes, reward terms, env info."""
    nxt = data["next"]
    done = nxt["done"].squeeze(-1)
    m = {"reward_mean": float(nxt["reward"].mean())}
    if ("next", "episode_reward") in data.keys(include_nested=True):
        ep = nxt["episode_reward"].squeeze(-1)[done]
        m["episode_return"] = float(ep.mean()) if ep.numel() else float("nan")
    m["episodes_done"] = int(done.sum())
    m["falls"] = int(nxt["terminated"].squeeze(-1).sum())
    if "reward_terms" in nxt.keys():
        for k, v in nxt["reward_terms"].items():
            m[f"reward_terms/{k}"] = float(v.mean())
    if "info" in nxt.keys():
        info = nxt["info"]
        if "v_avg" in info.keys() and "v_des" in info.keys():
            m["speed_abs_err"] = float((info["v_avg"][..., 0] - info["v_des"][..., 0]).abs().mean())
        if "episode_step" in info.keys() and bool(done.any()):
            m["episode_length"] = float(info["episode_step"].squeeze(-1)[done].float().mean())
        for k in ("saturated", "clipped", "non_foot_contact", "dr_mass_scale", "dr_friction", "dr_torque_scale"):
            if k in info.keys():  # dr_*: domain randomization draws (1 when off)
                m[f"info/{k}"] = float(info[k].mean())
        for k in ("sim_failure", "ll_fallback"):  # faults: totals over the batch
            if k in info.keys():
                m[f"faults/{k}"] = float(info[k].sum())
    return m


# keys a resume may change without allow_change: how the run is watched and where it runs, not
# what it computes (iterations: extending a run; its lr schedule then follows the new length)
RESUME_FREE = ("iterations", "threads", "learner_threads", "collector_restarts", "allow_change", "device",
               "collector.ray_address", "collector.ray_start_timeout_s", "collector.ray_memory_mb",
               "log.run_dir", "log.wandb", "log.wandb_online", "log.wandb_project", "log.tensorboard",
               "log.checkpoint_every", "log.keep_checkpoints", "log.eval_every", "log.progress", "log.overwrite",
               "recipe.recipe.train", "recipe.recipe.resume", "recipe.recipe.eval_video", "recipe.recipe.eval_worlds",
               "recipe.eval_env")
RUN_FILES = ("metrics.csv", "eval.csv", "config.json", "recipe.json", "config_history.jsonl", "best_actor.pt",
             "best_actor.pt.sha256", "best_actor.json")


class RunDirNotEmpty(FileExistsError):
    """A fresh run was pointed at a run dir that holds another run."""


class ResumeConfigChanged(ValueError):
    """A resume asked for a config that differs from the checkpointed run's."""


class Preempted(SystemExit):
    """SIGTERM stopped the run after checkpointing its last iteration (exit status 143)."""

    def __init__(self, message: str):
        super().__init__(143)
        self.message = message

    def __str__(self):
        return self.message


def _flatten(d, prefix="") -> dict:
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


ABSENT = "<absent>"  # a key one of the two configs does not have (e.g. a field added to the code since)


def config_changes(old: dict, new: dict) -> dict:
    """{dotted key: (old, new)} of the leaves that differ between two config dicts (ABSENT for a
    key only one of them has)."""
    a, b = _flatten(old), _flatten(new)
    return {k: (a.get(k, ABSENT), b.get(k, ABSENT)) for k in sorted(set(a) | set(b))
            if a.get(k, ABSENT) != b.get(k, ABSENT)}


def _allowed(key: str, allowed) -> bool:
    return any(key == a or key.startswith(a + ".") for a in allowed)


def _holds_a_run(run_dir: Path) -> list[str]:
    found = [n for n in RUN_FILES[:2] if (run_dir / n).exists()]
    if list((run_dir / "checkpoints").glob("iter_*.pt")):
        found.append("checkpoints/")
    return found


def _clear_run(run_dir: Path) -> None:
    for name in RUN_FILES:
        (run_dir / name).unlink(missing_ok=True)
    for folder in ("checkpoints", "videos"):
        for f in (run_dir / folder).glob("*") if (run_dir / folder).is_dir() else ():
            f.unlink()
    if (run_dir / "tensorboard").is_dir():  # the old run's event files (one folder per run id)
        shutil.rmtree(run_dir / "tensorboard")


def train(cfg: TrainConfig, env_fn, eval_fn=None, resume: str | None = None, recipe: dict | None = None,
          rank_eval=None) -> dict:
    """Run PPO; returns the last iteration's metrics (plus the last evaluation).

    resume: None (a fresh run into cfg.log.run_dir), a RUN_DIR to continue, or "auto" (continue
    cfg.log.run_dir when it holds a checkpoint, else start it). recipe: the calling recipe's own
    config (env settings ...), written to recipe.json, kept in each checkpoint and compared on
    resume like the TrainConfig."""
    auto = resume == "auto"
    run_dir = Path(cfg.log.run_dir if auto or not resume else resume)
    if resume and not auto and not (run_dir / "checkpoints").is_dir():
        raise ckpt_io.CheckpointError(f"cannot resume {run_dir}: it holds no checkpoints/ folder")
    with RunDirLock(run_dir):
        remove_stale_temps(run_dir)
        remove_stale_temps(run_dir / "checkpoints")
        ck = None
        if auto and not list((run_dir / "checkpoints").glob("iter_*.pt")):
            _clear_run(run_dir)  # nothing to continue: the leftovers of a run that never checkpointed go
        elif resume:  # a RUN_DIR, or "auto" with a checkpoint
            _, ck = ckpt_io.load_latest_good(run_dir / "checkpoints", set_aside=True)
        else:
            held = _holds_a_run(run_dir)
            if held and not cfg.log.overwrite:
                raise RunDirNotEmpty(f"{run_dir} already holds a run ({', '.join(held)}); a fresh run would mix its "
                                     f"metrics and checkpoints with it. Continue it (--resume {run_dir} or --resume "
                                     f"auto), delete it (--train.log.overwrite) or choose another run dir")
            if held:
                _clear_run(run_dir)
        changes = {}
        if ck is not None:
            changes = config_changes(ck.get("config", {}), config_to_dict(cfg))
            if recipe is not None and "recipe" in ck:
                changes.update(config_changes({"recipe": ck["recipe"]}, {"recipe": recipe}))
            # a key the checkpoint lacks is a config field added to the code since the run began (at
            # its default, which keeps the old behaviour): recorded, not refused
            refused = {k: v for k, v in changes.items() if v[0] != ABSENT
                       and not _allowed(k, RESUME_FREE) and not _allowed(k, cfg.allow_change)}
            if refused:
                listed = "; ".join(f"{k}: {a!r} -> {b!r}" for k, (a, b) in refused.items())
                raise ResumeConfigChanged(
                    f"resuming {run_dir} (iteration {ck.get('iteration')}) with a config that differs from the run's: "
                    f"{listed}. Resume with the run's settings, or allow the change explicitly "
                    f"(--train.allow-change {' '.join(sorted(refused))}); allowed changes go to config_history.jsonl")
        run_id = (ck.get("run_id", "") if ck is not None else uuid.uuid4().hex[:8])
        sigterm = _SigtermFlag()
        try:
            return _train(cfg, env_fn, eval_fn, ck, run_dir, run_id, recipe, changes, sigterm, rank_eval)
        finally:
            sigterm.restore()


def _record_start(run_dir: Path, cfg, recipe, ck, run_id: str, changes: dict) -> None:
    """config.json / recipe.json (the config in force) and one config_history.jsonl entry."""
    atomic_write_text(run_dir / "config.json", json.dumps(config_to_dict(cfg), indent=2))
    if recipe is not None:
        atomic_write_text(run_dir / "recipe.json", json.dumps(recipe, indent=2))
    entry = {"event": "resume" if ck is not None else "start", "time": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
             "run_id": run_id, "iteration": ck["iteration"] if ck is not None else 0,
             "changes": {k: list(v) for k, v in changes.items()}, "config": config_to_dict(cfg), "recipe": recipe}
    with open(run_dir / "config_history.jsonl", "a") as f:
        f.write(json.dumps(entry) + "\n")
        f.flush()
        os.fsync(f.fileno())


def _train(cfg: TrainConfig, env_fn, eval_fn, ck, run_dir: Path, run_id: str, recipe, changes, sigterm,
           rank_eval=None) -> dict:
    torch.set_num_threads(cfg.threads)
    run_dir.mkdir(parents=True, exist_ok=True)
    _record_start(run_dir, cfg, recipe, ck, run_id, changes)
    resume = ck is not None
    torch.manual_seed(cfg.seed)
    probe = env_fn()
    obs_dim = probe.observation_spec["observation"].shape[-1]
    rows = probe.batch_size.numel() if len(probe.batch_size) else 1
    env_cfg = getattr(getattr(probe, "base_env", probe), "cfg", None)  # a world env's config (envs/config.py)
    episode_steps = getattr(getattr(env_cfg, "episode", None), "episode_steps", cfg.steps_per_iter)
    ac = ActorCritic(cfg.policy, obs_dim, probe.action_spec)
    actor, critic = ac.actor, ac.critic
    probe.close()
    budget = int(np.ceil(cfg.steps_per_iter / max(1, episode_steps))) + 1
    start, frames, wall0 = 0, 0, 0.0
    rng_state = None
    if resume:
        actor.load_state_dict(ck["actor"])
        critic.load_state_dict(ck["critic"])
        if not cfg.policy.learn_std and any(k in changes for k in ("policy.std_fraction", "policy.min_std")):
            ac.reset_std()  # an allowed change of the fixed std takes effect (the checkpoint holds the old one)
    learner = Learner(ac, cfg.device)
    ppo = PPO(cfg.ppo, learner.l_ac, shifted_budget=budget)
    if resume:
        ppo.optim.load_state_dict(ck["optim"])  # its state moves to the parameters' device
        start, frames, rng_state = ck["iteration"], ck["frames"], ck["torch_rng"]
        wall0 = ck.get("wall_s", 0.0)
    # the critic's values and recurrent states are the learner's (PPO.update -> ac.critic_pass)
    policy = ac.collection_policy(collect_critic=False)
    fpb = rows * cfg.steps_per_iter * (cfg.collector.workers if cfg.collector.backend != "single" else 1)
    collector = make_collector(cfg.collector, env_fn, policy, fpb, total_frames=fpb * (cfg.iterations + 1))
    sigterm.reinstall()
    logger = _make_logger(cfg, run_dir, run_id, recipe) if cfg.log.wandb else None
    tb = _tensorboard_logger(run_dir, run_id) if cfg.log.tensorboard else None
    keep = start if resume else None
    metrics_csv, eval_csv = _CSV(run_dir / "metrics.csv", keep), _CSV(run_dir / "eval.csv", keep)
    best = _BestEval(run_dir, rank_eval, start if resume else 0) if rank_eval is not None else None
    if rng_state is not None:
        torch.set_rng_state(rng_state)
    bar = None
    if cfg.log.progress:
        from tqdm import tqdm  # noqa: PLC0415

        bar = tqdm(total=cfg.iterations, initial=start, desc=run_dir.name)
    it_iter = iter(collector)
    last, t_start, restarts = {}, time.perf_counter(), 0
    done_it, done_frames = start, frames  # the last finished iteration
    for it in range(start + 1, cfg.iterations + 1):
        t0 = time.perf_counter()
        rng_before = torch.get_rng_state()
        if cfg.policy.std_scheduled:  # this iteration's fixed std, for its collection and its loss
            learner.set_std_fraction(cfg.policy.std_fraction_at(it, cfg.iterations))
        while True:
            try:  # every call here talks to the workers
                check_workers(collector)
                collector.update_policy_weights_()
                seed_collector(collector, cfg.seed * 100_003 + it)
                data = next(it_iter)
                break
            except Exception as e:  # a dead worker, a lost Ray actor, an env that raised
                if restarts >= cfg.collector_restarts:
                    torch.set_rng_state(rng_before)
                    if cfg.policy.std_scheduled:  # the checkpoint of done_it holds done_it's std
                        learner.set_std_fraction(cfg.policy.std_fraction_at(max(1, done_it), cfg.iterations))
                    wall = wall0 + time.perf_counter() - t_start
                    _checkpoint(run_dir, cfg, done_it, done_frames, actor, critic, ppo, wall, run_id, recipe)
                    _shutdown_quietly(collector)
                    raise CollectorFailure(
                        f"collection failed at iteration {it} after {restarts} collector restart(s): "
                        f"{type(e).__name__}: {e}. Checkpoint of iteration {done_it} written to "
                        f"{run_dir / 'checkpoints'}; continue with --resume {run_dir}") from e
                restarts += 1
                warnings.warn(f"collection failed at iteration {it} ({type(e).__name__}: {e}); restarting the "
                              f"collector ({restarts}/{cfg.collector_restarts})", RuntimeWarning, stacklevel=2)
                _shutdown_quietly(collector)
                collector = make_collector(cfg.collector, env_fn, policy, fpb,
                                           total_frames=fpb * (cfg.iterations + 1))
                sigterm.reinstall()
                it_iter = iter(collector)
                torch.set_rng_state(rng_before)  # after make_collector, which draws from it (as on resume)
        t_collect = time.perf_counter() - t0
        data = data.reshape(-1, data.shape[-1])
        frames += data.numel()
        m = batch_metrics(data)
        t1 = time.perf_counter()
        torch.set_num_threads(cfg.learner_threads)
        lr = cfg.ppo.lr_at(it, cfg.iterations)  # from the config each iteration, also after a resume
        ppo.set_lr(lr)
        batch = learner.batch(data)
        m.update(ppo.update(batch))
        m["lr"] = lr
        torch.set_num_threads(cfg.threads)
        for norm in learner.l_ac.normalizers():  # after the epochs: log-probs stay consistent
            norm.update(batch["observation"])
        learner.publish()
        t_learn = time.perf_counter() - t1
        m.update({"iteration": it, "frames": frames, "time_collect_s": t_collect, "time_learn_s": t_learn,
                  "samples_per_s": data.numel() / (t_collect + t_learn), "log_std": ac.std_log(),
                  "wall_s": wall0 + time.perf_counter() - t_start, "learner_share": t_learn / (t_collect + t_learn)})
        metrics_csv.write(m)
        row = {f"train/{k}": v for k, v in m.items()}  # one W&B history row per iteration
        if eval_fn is not None and cfg.log.eval_every and (it % cfg.log.eval_every == 0 or it == cfg.iterations):
            ev = {"iteration": it, "frames": frames, **eval_fn(actor)}
            rich = {k: ev.pop(k) for k in [k for k in ev if k.startswith(("table/", "video/"))]}
            eval_csv.write(ev)
            if best is not None:
                best.offer(ev, actor, cfg, m["wall_s"], run_id, recipe)
            m.update({f"eval/{k}": v for k, v in ev.items()})
            row.update({f"eval/{k}": v for k, v in ev.items()})
            if logger is not None:
                _log_rich(logger, rich, frames, run_dir, row)
        if logger is not None:
            logger.experiment.log({**row, "samples": frames})
        if tb is not None:
            for k, v in row.items():
                if isinstance(v, (int, float, np.floating, np.integer)) and np.isfinite(v):
                    tb.log_scalar(k, float(v), step=frames)
        if bar is None:  # --no-progress (cluster jobs): one line per iteration
            print(_progress_line(m, cfg.iterations), flush=True)
        stop = sigterm.received
        if it % cfg.log.checkpoint_every == 0 or it == cfg.iterations or stop:
            _checkpoint(run_dir, cfg, it, frames, actor, critic, ppo, m["wall_s"], run_id, recipe)
        done_it, done_frames = it, frames
        if bar is not None:
            bar.update(1)
            bar.set_postfix(**_return_text(m), sps=f"{m['samples_per_s']:.0f}")
        last = m
        if stop:  # SIGTERM: this iteration is checkpointed; the run ends below
            break
    collector.shutdown()
    if bar is not None:
        bar.close()
    if logger is not None:
        logger.experiment.finish()
    if tb is not None:
        tb.experiment.close()
    if last and last["iteration"] < cfg.iterations:  # only a SIGTERM ends the loop early
        msg = (f"SIGTERM: stopped after iteration {last['iteration']} of {cfg.iterations}, checkpointed to "
               f"{run_dir / 'checkpoints'}; continue with --resume {run_dir} (or --resume auto)")
        print(msg, file=sys.stderr, flush=True)
        raise Preempted(msg)
    print(_summary(last, run_dir, start), flush=True)
    return last


def _return_text(m: dict) -> dict:
    """{"ret": episode return} or, when no episode ended in the batch (e.g. Digit's short
    quick-preset batches), {"r/step": mean reward per step}."""
    ret = m.get("episode_return", float("nan"))
    return {"ret": f"{ret:.1f}"} if np.isfinite(ret) else {"r/step": f"{m.get('reward_mean', float('nan')):.3f}"}


def _progress_line(m: dict, iterations: int) -> str:
    """The per-iteration console line of a run without a progress bar."""
    parts = [f"iter {m['iteration']}/{iterations}", f"samples {m['frames']}",
             *(f"{k} {v}" for k, v in _return_text(m).items()),
             f"sps {m['samples_per_s']:.0f}", f"wall {m['wall_s'] / 60:.1f} min"]
    if "eval/speed_rmse" in m:
        parts.append(f"eval rmse {m['eval/speed_rmse']:.3f} falls {m.get('eval/falls', float('nan')):g}")
    return " | ".join(parts)


def _summary(last: dict, run_dir: Path, start: int) -> str:
    """End-of-run summary: iterations, samples, time, the last evaluation, where things are."""
    if not last:
        return f"run {run_dir}: nothing to do (already at iteration {start})"
    lines = [f"run {run_dir} done: iterations {start + 1}..{last['iteration']}, {last['frames']} samples, "
             f"{last['wall_s'] / 60:.1f} min of training"]
    ev = {k[5:]: v for k, v in last.items() if k.startswith("eval/") and k not in ("eval/iteration", "eval/frames")}
    if ev:
        lines.append("  last eval: " + ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
                                               for k, v in ev.items()))
    lines.append(f"  metrics {run_dir / 'metrics.csv'}, checkpoints {run_dir / 'checkpoints'}")
    return "\n".join(lines)


class CollectorFailure(RuntimeError):
    """Collection failed more often than TrainConfig.collector_restarts allows."""


def _shutdown_quietly(collector) -> None:
    """Shut a (possibly broken) collector down; its own errors are reported, not raised."""
    try:
        collector.shutdown()
    except Exception as e:  # noqa: BLE001  (a broken collector may fail any way while closing)
        warnings.warn(f"collector shutdown failed: {type(e).__name__}: {e}", RuntimeWarning, stacklevel=2)


class _SigtermFlag:
    """SIGTERM sets `received` (the loop checkpoints and stops after the running iteration)
    instead of killing the process mid-write; restore() puts the previous handler back. Only the
    main thread can install a handler: elsewhere SIGTERM keeps its default."""

    def __init__(self):
        self.received, self.previous = False, None
        try:
            self.previous = signal.signal(signal.SIGTERM, self._handle)
        except ValueError:  # not the main thread
            self.previous = None

    def _handle(self, signum, frame):
        self.received = True

    def reinstall(self):
        """Take SIGTERM back after something replaced the handler: ray.init installs its own,
        which aborts the process (exit -6) instead of letting the iteration finish."""
        if self.previous is not None:
            signal.signal(signal.SIGTERM, self._handle)

    def restore(self):
        if self.previous is not None:
            signal.signal(signal.SIGTERM, self.previous)
            self.previous = None


class _BestEval:
    """The actor of the best periodic evaluation so far, kept as <run_dir>/best_actor.pt (actor
    only, as tsl_rl.checkpoint.save_actor_only writes; atomic) with best_actor.json (its iteration,
    frames and evaluation row). `rank(row)` orders eval.csv rows, lowest best (the task-space
    recipes: fewest falls, then the fall-penalized SWEEP RMSE). The best so far is read back from
    eval.csv, so a resume (which drops the rows after its checkpoint) goes on with the same
    choice; a kept file from an iteration after the resumed checkpoint is removed (the iteration
    is redone). An evaluation equal to the best keeps the earlier one."""

    def __init__(self, run_dir: Path, rank, start: int):
        self.rank, self.path, self.meta = rank, run_dir / "best_actor.pt", run_dir / "best_actor.json"
        self.score = None
        if self.meta.exists() and json.loads(self.meta.read_text())["iteration"] > start:
            for p in (self.path, ckpt_io.digest_path(self.path), self.meta):
                p.unlink(missing_ok=True)
        eval_path = run_dir / "eval.csv"  # already cut back to the resumed checkpoint (_CSV)
        if start and eval_path.exists():
            with eval_path.open() as f:
                self.score = min((self.rank({k: float(v) for k, v in row.items() if _is_number(v)})
                                  for row in csv.DictReader(f)), default=None)

    def offer(self, ev: dict, actor, cfg, wall_s: float, run_id: str, recipe) -> None:
        score = self.rank(ev)
        if self.score is not None and not score < self.score:
            return
        self.score = score
        ck = {"iteration": ev["iteration"], "frames": ev["frames"], "wall_s": wall_s, "actor": actor.state_dict(),
              "config": config_to_dict(cfg), "run_id": run_id, "tsl_rl_version": tsl_rl.__version__,
              **({"recipe": recipe} if recipe is not None else {})}
        ckpt_io.save(self.path, ckpt_io.actor_only(
            ck, f"the best periodic evaluation of run {run_id} up to iteration {ev['iteration']}"))
        row = {k: float(v) for k, v in ev.items() if isinstance(v, (int, float, np.floating, np.integer))}
        atomic_write_text(self.meta, json.dumps({"iteration": int(ev["iteration"]), "frames": int(ev["frames"]),
                                                 "eval": row}, indent=1) + "\n")


def checkpoint_name(it: int, run_id: str) -> str:
    """iter_<iteration>_<run id>.pt (iter_<iteration>.pt for runs made before run ids)."""
    return f"iter_{it:06d}_{run_id}.pt" if run_id else f"iter_{it:06d}.pt"


def _checkpoint(run_dir: Path, cfg: TrainConfig, it, frames, actor, critic, ppo, wall_s: float, run_id: str,
                recipe) -> None:
    ck = {"iteration": it, "frames": frames, "wall_s": wall_s, "actor": actor.state_dict(),
          "critic": critic.state_dict(), "optim": ppo.optim.state_dict(), "torch_rng": torch.get_rng_state(),
          "config": config_to_dict(cfg), "run_id": run_id, "tsl_rl_version": tsl_rl.__version__}
    if recipe is not None:
        ck["recipe"] = recipe
    ckpt_io.save(run_dir / "checkpoints" / checkpoint_name(it, run_id), ck)
    # only this run's checkpoints (a dir holds one run, but never delete another's by mistake)
    ckpt_io.prune(run_dir / "checkpoints", cfg.log.keep_checkpoints,
                  pattern=f"iter_*_{run_id}.pt" if run_id else "iter_??????.pt")


def _tensorboard_logger(run_dir: Path, run_id: str):
    """Torchrl's TensorboardLogger writing <run_dir>/tensorboard/<run id>; a resume appends a new
    event file there (TensorBoard joins them by step)."""
    try:
        import torch.utils.tensorboard  # noqa: F401, PLC0415  (fails without the tensorboard package)
        from torchrl.record.loggers import TensorboardLogger  # noqa: PLC0415
    except ImportError as e:
        raise ImportError("LogConfig.tensorboard needs the tensorboard package: pip install -e '.[tensorboard]'") from e
    return TensorboardLogger(exp_name=run_id or run_dir.name, log_dir=str(run_dir / "tensorboard"))


def _log_rich(logger, rich: dict, frames: int, run_dir: Path, row: dict) -> None:
    """eval_fn's "table/<name>" (list of row dicts) as W&B tables and "video/<name>" (uint8
    (T, H, W, 3) frames, one per 2 HL steps: 16.7 Hz) as W&B videos, kept as
    <run_dir>/videos/<name>_<frames>.gif (a GIF written with PIL: wandb's own encoder needs moviepy)."""
    import wandb  # noqa: PLC0415
    from PIL import Image  # noqa: PLC0415  (matplotlib's dependency)

    for key, value in rich.items():
        if key.startswith("table/") and value:
            cols = list(value[0])
            table = wandb.Table(columns=cols, data=[[row[c] for c in cols] for row in value])
            row[f"eval/{key[6:]}"] = table
        elif key.startswith("video/") and value is not None and len(value):
            images = [Image.fromarray(f) for f in np.asarray(value, dtype=np.uint8)]
            path = run_dir / "videos" / f"{key[6:]}_{frames}.gif"

            def write(tmp, imgs=images):
                imgs[0].save(tmp, format="GIF", save_all=True, append_images=imgs[1:], duration=60, loop=0)

            atomic_write(path, write)
            row[f"eval/{key[6:]}"] = wandb.Video(str(path), format="gif")


def _make_logger(cfg: TrainConfig, run_dir: Path, run_id: str = "", recipe: dict | None = None):
    """Torchrl's WandbLogger for the run: one W&B run per training run (its id from the run id, so
    a resume continues the same W&B run), the TrainConfig and the recipe (robot, env, worlds,
    randomization ...) as its config, every train/ and eval/ key plotted against "samples"."""
    os.environ.setdefault("WANDB_MODE", "online" if cfg.log.wandb_online else "offline")
    os.environ.setdefault("WANDB_SILENT", "true")
    from torchrl.record.loggers import WandbLogger  # noqa: PLC0415

    wandb_id = re.sub(r"[^A-Za-z0-9_-]", "-", f"{run_dir.name}-{run_id}")[-64:] if run_id else None
    config = {**config_to_dict(cfg), **({"recipe": recipe} if recipe is not None else {})}
    logger = WandbLogger(exp_name=run_dir.name, offline=not cfg.log.wandb_online, save_dir=str(run_dir),
                         id=wandb_id, project=cfg.log.wandb_project, log_env_packages=False, config=config,
                         resume="allow")
    logger.experiment.define_metric("samples")
    for prefix in ("train/*", "eval/*"):
        logger.experiment.define_metric(prefix, step_metric="samples")
    return logger


def load_actor(checkpoint: str, obs_dim: int, action_spec):
    """Actor (with its normalizer) from a checkpoint file; returns (actor, TrainConfig dict).
    Raises tsl_rl.checkpoint.CheckpointError naming a missing, corrupt or truncated file."""
    ck = ckpt_io.load(checkpoint)
    pcfg = PolicyConfig(**ck["config"]["policy"])
    actor = ActorCritic(pcfg, obs_dim, action_spec).actor
    actor.load_state_dict(ck["actor"])
    return actor, ck["config"]
