"""make_collector(cfg, env_fn, policy): one factory for single-process, multiprocess and Ray
collection. In the learning code Ray appears only here.

Every backend resets its envs at the start of each batch (reset_at_each_iter), so a batch is a
function of the policy weights and the seed given with `set_seed` only: resumed runs reproduce
uninterrupted ones exactly. Batches are reshaped by the trainer to [rows, T].

The ("next", ...) copies of the keys the policy writes under "next" (its recurrent states) are
dropped from every batch (DropNextKeys; in Ray's workers before the transfer): they equal the
root keys of the following step, the loss and GAE never read them (the advantages are the same
to the bit), and with 2 x 128-unit LSTMs they were half of a batch's bytes. The trainer's policy
collects without the critic (tsl_rl.policy.ActorCritic.collection_policy(collect_critic=False)): the
primers' zero copies of the critic's state are dropped as well, and the learner's critic_pass writes the
critic's states and values over the whole batch.
"""

import os
from dataclasses import dataclass

import torch
from torchrl.collectors import Collector, MultiSyncCollector
from torchrl.collectors.weight_update import RayWeightUpdater  # imports Ray only when used
from torchrl.envs import EnvCreator

BACKENDS = ("single", "multiprocess", "ray")


@dataclass(frozen=True)
class CollectorConfig:
    """Where experience is collected."""

    backend: str = "single"  # single | multiprocess | ray
    workers: int = 1  # processes (multiprocess) or Ray actors (ray); each holds one batched env
    ray_address: str = ""  # "" starts a local Ray on 127.0.0.1; else an existing cluster's address
    ray_cpus_per_worker: float = 1.0
    ray_memory_mb: int = 1024  # per Ray actor
    ray_start_timeout_s: float = 600.0  # for every remote collector to start

    def __post_init__(self):
        if self.backend not in BACKENDS:
            raise ValueError(f"unknown collector backend {self.backend!r}; expected one of {BACKENDS}")
        if self.workers < 1:
            raise ValueError(f"workers must be >= 1, got {self.workers}")


def _init_ray(cfg: CollectorConfig):
    import ray  # noqa: PLC0415  (optional dependency, only for this backend)

    if not ray.is_initialized():
        os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
        os.environ.setdefault("RAY_AUTH_MODE", "disabled")
        os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
        here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
        runtime_env = {"env_vars": {"PYTHONPATH": here, "OMP_NUM_THREADS": "1"}}
        if cfg.ray_address:
            ray.init(address=cfg.ray_address, runtime_env=runtime_env, log_to_driver=False)
        else:
            ray.init(_node_ip_address="127.0.0.1", include_dashboard=False, num_cpus=max(2, cfg.workers),
                     runtime_env=runtime_env, log_to_driver=False, object_store_memory=300 * 2**20)


class DropNextKeys:
    """Collector postproc: the batch without the given keys (the ("next", ...) copies of the
    recurrent states, and the env's zero copies of the states the learner writes); picklable, for
    workers."""

    def __init__(self, keys):
        self.keys = tuple(keys)

    def __call__(self, batch):
        return batch.exclude(*self.keys) if self.keys else batch


def make_collector(cfg: CollectorConfig, env_fn, policy, frames_per_batch: int, total_frames: int):
    """Collector yielding batches of `frames_per_batch` frames (summed over workers)."""
    learner = tuple(getattr(policy, "learner_keys", ()))  # written by the learner (critic_pass)
    drop = DropNextKeys([k for k in getattr(policy, "out_keys", ()) if isinstance(k, tuple) and k[0] == "next"]
                        + [("next", k) for k in learner] + list(learner))
    common = dict(frames_per_batch=frames_per_batch, total_frames=total_frames, postproc=drop)
    if cfg.backend == "single":
        return Collector(env_fn, policy, reset_at_each_iter=True, **common)
    if cfg.backend == "multiprocess":
        creator = EnvCreator(env_fn)
        return MultiSyncCollector([creator] * cfg.workers, policy, reset_at_each_iter=True, **common)
    from tensordict import TensorDict  # noqa: PLC0415
    from torchrl.collectors.distributed import RayCollector  # noqa: PLC0415

    _init_ray(cfg)
    # Weights travel through Ray's object store (one ray.put per update, then each actor's
    # update_policy_weights_ task, ordered before its next collection task). torchrl 0.14.1's
    # default RayWeightSyncScheme builds a gloo process group on the driver's hostname address
    # instead, and a worker on a second raylet never joined it (DistStoreError, key .../0/1);
    # see cluster/README.md.
    updater = _ObjectStoreWeights(policy_weights=TensorDict.from_module(policy).data.lock_())
    # reset_at_each_iter goes to RayCollector itself: torchrl 0.14.1 overwrites the value given in
    # collector_kwargs with its own argument (default False), and the Ray workers then carried
    # their episodes across batches
    col = RayCollector([env_fn] * cfg.workers, policy, num_collectors=cfg.workers, sync=True,
                       reset_at_each_iter=True,
                       collector_class=Collector, collector_kwargs={"postproc": drop},
                       weight_updater=updater,
                       remote_configs={"num_cpus": cfg.ray_cpus_per_worker, "num_gpus": 0,
                                       "memory": cfg.ray_memory_mb * 2**20,
                                       "scheduling_strategy": "SPREAD"},  # one worker per node first
                       **common)
    updater.bind(col.remote_collectors)
    import ray  # noqa: PLC0415

    # fail here, with a timeout, if a worker cannot start (imports take a while on a loaded node)
    ray.get([rc.__ray_ready__.remote() for rc in col.remote_collectors], timeout=cfg.ray_start_timeout_s)
    col.update_policy_weights_()  # the bound weights (a module argument would be shipped whole)
    return col


class _ObjectStoreWeights(RayWeightUpdater):
    """RayWeightUpdater whose remote collectors are bound after the RayCollector has made them;
    every update reaches every worker (max_interval=0)."""

    def __init__(self, policy_weights):
        super().__init__(policy_weights=policy_weights, remote_collectors=[], max_interval=0)

    def bind(self, remote_collectors):
        self.remote_collectors = list(remote_collectors)
        self._batches_since_weight_update = [0] * len(self.remote_collectors)


class WorkerDied(RuntimeError):
    """A collector worker process is gone."""


def _seed_torch(actor, seed: int) -> None:
    torch.manual_seed(seed)


def seed_collector(collector, seed: int) -> None:
    """collector.set_seed(seed) (the envs), and for Ray workers also their torch RNG (seed + i for
    worker i): a Ray worker is a fresh process with an unseeded torch RNG, so the policy's
    exploration noise, and with it every batch, differed between two identical runs and between
    a run and its resume. Multiprocess workers are forked with the trainer's RNG state and the
    single collector uses it directly, so they are left as they were (runs resume bit-identically)."""
    collector.set_seed(seed)
    remotes = getattr(collector, "remote_collectors", None)
    if remotes:
        import ray  # noqa: PLC0415

        ray.get([rc.__ray_call__.remote(_seed_torch, seed + i) for i, rc in enumerate(remotes)])


def check_workers(collector) -> None:
    """Raise WorkerDied if a multiprocess collector's worker has exited: talking to it (weight
    sync, seeding) would wait forever for its reply (torchrl 0.14.1). Ray actors that die raise
    on their own (RayActorError)."""
    for i, p in enumerate(getattr(collector, "procs", None) or ()):
        if not p.is_alive():
            raise WorkerDied(f"collector worker {i} (pid {p.pid}) exited with code {p.exitcode}")
