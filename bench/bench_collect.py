"""Collection throughput: the env alone vs collectors with the LSTM actor-critic policy.

    python bench/bench_collect.py [--robot rabbit | rabbit_e2e | ...] [--worlds 32] [--steps 150]

Rows: env.step loop with a fixed action (the env's own rate, TorchRL EnvBase included);
Collector (single process) with the LSTM actor+critic (2x128 each) and random exploration, once
as TorchRL's module chain (TensorDictSequential(actor, critic)) and once as the trainer's fused
tsl_rl.policy.RolloutPolicy (same numbers); MultiSyncCollector and RayCollector with 2 workers
each holding one batched env, with the RolloutPolicy. ratio = samples/s / the env's own
samples/s. Appends rows to bench/results_collect.md.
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

from envs import TrainingEnvFactory, make_env
from tsl_rl.collect import CollectorConfig, make_collector
from tsl_rl.policy import PolicyConfig, make_actor_critic, rollout_policy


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


def collector_rate(robot, worlds, steps, backend, workers, repeats, fused=True):
    pcfg = PolicyConfig()
    factory = TrainingEnvFactory(robot, pcfg, num_worlds=worlds)
    probe = factory()
    actor, critic = make_actor_critic(pcfg, probe.observation_spec["observation"].shape[-1], probe.action_spec)
    n = workers if backend != "single" else 1
    fpb = worlds * steps * n
    policy = rollout_policy(actor, critic) if fused else TensorDictSequential(actor, critic)
    col = make_collector(CollectorConfig(backend=backend, workers=workers), factory, policy,
                         frames_per_batch=fpb, total_frames=fpb * (repeats + 2))
    it = iter(col)
    next(it)  # warm-up batch (worker start-up)
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        data = next(it)
        rates.append(data.numel() / (time.perf_counter() - t0))
    col.shutdown()
    return max(rates)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--robot", default="rabbit")
    p.add_argument("--worlds", type=int, default=32)
    p.add_argument("--steps", type=int, default=150)
    p.add_argument("--repeats", type=int, default=3, help="batches timed per row; the best is reported "
                   "(the least disturbed on a shared machine)")
    a = p.parse_args()
    torch.set_num_threads(1)
    os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
    base = env_alone(a.robot, a.worlds, a.steps, a.repeats)
    rows = [("env alone (fixed action)", 1, base)]
    rows.append(("Collector + LSTM (TorchRL module chain)", 1,
                 collector_rate(a.robot, a.worlds, a.steps, "single", 1, a.repeats, fused=False)))
    rate = functools.partial(collector_rate, a.robot, a.worlds, a.steps, repeats=a.repeats)
    rows.append(("Collector + LSTM (RolloutPolicy)", 1, rate("single", 1)))
    rows.append(("MultiSyncCollector + LSTM", 2, rate("multiprocess", 2)))
    rows.append(("RayCollector + LSTM", 2, rate("ray", 2)))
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
