"""Collection throughput: the env alone vs collectors with the LSTM actor-critic policy.

    python bench/bench_collect.py [--robot rabbit | rabbit_e2e | ...] [--worlds 32] [--steps 150] [--single-only]

Rows: env.step loop with a fixed action (the env's own rate, TorchRL EnvBase included); the
same loop replaying the trainer's collector's actions from its seed (the same episodes and
resets as that collector, checked reward for reward); Collector (single process) with the LSTM
actor+critic (2x128 each) and random exploration, as TorchRL's module chain
(TensorDictSequential(actor, critic)), as the fused tsl_rl.policy.RolloutPolicy (ActorCritic.step) with the
critic in the loop (same numbers), and as the trainer collects (RolloutPolicy, actor only; the
critic's pass is the learner's `ActorCritic.critic_pass`, timed on its own and printed); MultiSyncCollector and
RayCollector with 2 workers each holding one batched env, with the trainer's policy.
ratio = samples/s / the env's own samples/s with the fixed action (the first row). Appends rows
to bench/results_collect.md.
"""

import argparse
import functools
import os
import platform
import subprocess
import time
from pathlib import Path

import torch
import torchrl
from tensordict.nn import TensorDictSequential

from envs import EnvFactory, make_env
from tsl_rl.collect import CollectorConfig, make_collector
from tsl_rl.policy import ActorCritic, PolicyConfig
from tsl_rl.train import TrainingEnvFactory


def env_alone(robot, worlds, steps, repeats):
    env = make_env(robot, num_worlds=worlds)
    td = env.reset()
    mid = (env.action_spec.space.low + env.action_spec.space.high) / 2  # a fixed mid-range action
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(steps):
            td["action"] = mid.clone()
            td = env.step_and_maybe_reset(td)[1]
        rates.append(worlds * steps / (time.perf_counter() - t0))
    return max(rates)


def collector_rate(robot, worlds, steps, backend, workers, repeats, policy_kind="trainer", keep=None):
    """Best samples/s over `repeats` seeded batches; policy_kind: "chain" (TorchRL modules),
    "critic" (RolloutPolicy with the critic), "trainer" (RolloutPolicy, actor only). keep, a dict,
    receives the last batch, its seed and the critic_pass time of the trainer's path."""
    pcfg = PolicyConfig()
    factory = TrainingEnvFactory(EnvFactory(robot, num_worlds=worlds), pcfg)
    probe = factory()
    ac = ActorCritic(pcfg, probe.observation_spec["observation"].shape[-1], probe.action_spec)
    n = workers if backend != "single" else 1
    fpb = worlds * steps * n
    policy = {"chain": lambda: TensorDictSequential(ac.actor, ac.critic),
              "critic": lambda: ac.collection_policy(collect_critic=True),
              "trainer": lambda: ac.collection_policy(collect_critic=False)}[policy_kind]()
    col = make_collector(CollectorConfig(backend=backend, workers=workers), factory, policy,
                         frames_per_batch=fpb, total_frames=fpb * (repeats + 2))
    it = iter(col)
    next(it)  # warm-up batch (worker start-up)
    rates = []
    for r in range(repeats):
        seed = 1000 + r
        col.set_seed(seed)
        t0 = time.perf_counter()
        data = next(it)
        rates.append(data.numel() / (time.perf_counter() - t0))
    col.shutdown()
    if keep is not None:
        keep.update(data=data.reshape(-1, data.shape[-1]), seed=seed)
        if policy_kind == "trainer":
            times = []
            for _ in range(repeats):
                batch = keep["data"].clone()
                t0 = time.perf_counter()
                ac.critic_pass(batch)
                times.append(time.perf_counter() - t0)
            keep["critic_pass_s"] = min(times)
    return max(rates)


def env_replay(robot, worlds, repeats, data, seed):
    """The env alone stepping a collected batch's actions from its seed: the collector's episodes
    and resets, without the policy and the collector (rewards checked against the batch)."""
    env = make_env(robot, num_worlds=worlds)
    actions = data["action"]
    rates = []
    for _ in range(repeats):
        env.set_seed(seed)
        td = env.reset()
        rewards = []
        t0 = time.perf_counter()
        for t in range(actions.shape[1]):
            td["action"] = actions[:, t].clone()
            out, td = env.step_and_maybe_reset(td)
            rewards.append(out["next", "reward"])
        rates.append(actions.shape[0] * actions.shape[1] / (time.perf_counter() - t0))
        if not torch.equal(torch.stack(rewards, 1), data["next", "reward"]):
            raise RuntimeError("the replayed episodes differ from the collector's (seeding changed?)")
    return max(rates)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--robot", default="rabbit")
    p.add_argument("--worlds", type=int, default=32)
    p.add_argument("--steps", type=int, default=150)
    p.add_argument("--repeats", type=int, default=3, help="batches timed per row; the best is reported "
                   "(the least disturbed on a shared machine)")
    p.add_argument("--single-only", action="store_true", help="skip the MultiSync and Ray rows")
    a = p.parse_args()
    torch.set_num_threads(1)
    os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
    base = env_alone(a.robot, a.worlds, a.steps, a.repeats)
    rows = [("env alone (fixed action)", 1, base)]
    rate = functools.partial(collector_rate, a.robot, a.worlds, a.steps, repeats=a.repeats)
    rows.append(("Collector + LSTM (TorchRL module chain)", 1, rate("single", 1, policy_kind="chain")))
    rows.append(("Collector + LSTM (RolloutPolicy, critic in the loop)", 1, rate("single", 1, policy_kind="critic")))
    kept = {}
    trainer = rate("single", 1, keep=kept)
    replay = env_replay(a.robot, a.worlds, a.repeats, kept["data"], kept["seed"])
    rows.insert(1, ("env alone (the trainer's collector's actions)", 1, replay))
    rows.append(("Collector + LSTM (trainer: RolloutPolicy, actor only)", 1, trainer))
    if not a.single_only:
        rows.append(("MultiSyncCollector + LSTM (trainer's policy)", 2, rate("multiprocess", 2)))
        rows.append(("RayCollector + LSTM (trainer's policy)", 2, rate("ray", 2)))
    n, t_cp = kept["data"].numel(), kept["critic_pass_s"]
    print(f"trainer's Collector / env alone on the same episodes: {trainer / replay:.2f}; the learner's "
          f"critic_pass over that batch: {t_cp * 1e3:.0f} ms ({t_cp / n * 1e6:.1f} us per sample, "
          f"{n / (n / trainer + t_cp):.0f} samples/s with it)")
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    lines = [f"| {time.strftime('%Y-%m-%d')} | {commit} | {platform.machine()} {os.cpu_count()}cpu | "
             f"{torchrl.__version__} | {a.robot} x{a.worlds} | {name} | {w} | {r:.0f} | {r / base:.2f} |"
             for name, w, r in rows]
    head = "| date | commit | machine | torchrl | env | path | workers | samples/s | ratio to env alone |"
    print(head)
    print("\n".join(lines))
    out = Path(__file__).parent / "results_collect.md"
    text = out.read_text() if out.exists() else "# Bench results (appended by the scripts in bench/)\n"
    if "## bench_collect.py" not in text:
        text += "\n## bench_collect.py\n\n" + head + "\n|" + "---|" * 9 + "\n"
    out.write_text(text + "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
