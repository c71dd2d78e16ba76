"""Submit recipe runs to a Ray cluster through the Ray Jobs API: one job per (preset, seed).

    python -m cluster.submit sweep --address http://127.0.0.1:8265 --recipe recipes/rabbit_ppo.py \
        --presets default --seeds 0 1 2 --name rabbit -- --train.iterations 400
    python -m cluster.submit list   --address http://127.0.0.1:8265
    python -m cluster.submit logs   --address http://127.0.0.1:8265 JOB_ID [--follow]
    python -m cluster.submit wait   --address http://127.0.0.1:8265 [JOB_ID ...]
    python -m cluster.submit stop   --address http://127.0.0.1:8265 JOB_ID

Run names are <name>-<preset>-s<seed>; each job writes runs/<run name>/ and logs to the W&B group
<name> (WANDB_RUN_GROUP) under the run name (WANDB_NAME). The runtime env ships the working
directory (without runs/, results/, .git and checkpoints) and puts it first on PYTHONPATH; on a
cluster without tsl-rl installed pass --pip to install the project in the runtime env (or use an
image with it). Submitted job ids are remembered in cluster/.jobs.json for list/wait/stop.
"""

import argparse
import json
import os
import shlex
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
JOBS_FILE = ROOT / "cluster" / ".jobs.json"
EXCLUDES = ["runs/", "results/", ".git/", "*.pt", "wandb/", ".pytest_cache/", "__pycache__/", "*.egg-info/"]
TERMINAL = ("SUCCEEDED", "FAILED", "STOPPED")


def run_name(name: str, preset: str, seed: int) -> str:
    """The run (and job) name of one combination."""
    return f"{name}-{preset}-s{seed}"


def entrypoint(recipe: str, preset: str, seed: int, name: str, extra: list[str] | tuple = (),
               output_root: str = "runs") -> str:
    """The shell command a job runs (templates in cluster/ use the same form). On a real cluster
    output_root should be shared storage: a job's working directory is deleted with the job.
    `--resume auto`: a re-submitted (or requeued, preempted) job continues its run from the last
    checkpoint instead of starting a second run in the same dir (which train() refuses)."""
    rn = run_name(name, preset, seed)
    args = ["python", recipe, "--preset", preset, "--train.seed", str(seed),
            "--train.log.run-dir", f"{output_root}/{rn}", "--train.log.no-progress", "--resume", "auto", *extra]
    return " ".join(shlex.quote(a) for a in args)


def runtime_env(name: str, run: str, pip: bool = False) -> dict:
    """Ray runtime env of a job: the working directory, W&B naming, optional pip install."""
    env = {"working_dir": str(ROOT), "excludes": EXCLUDES,
           "env_vars": {"PYTHONPATH": ".", "WANDB_RUN_GROUP": name, "WANDB_NAME": run,
                        # offline unless the submitter asks (WANDB_MODE=online on the submitting shell)
                        "WANDB_MODE": os.environ.get("WANDB_MODE", "offline"), "OMP_NUM_THREADS": "1",
                        "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0"}}
    if pip:
        env["pip"] = [str(ROOT)]
    return env


def _client(address: str):
    from ray.job_submission import JobSubmissionClient  # noqa: PLC0415  (ray is an optional extra)

    return JobSubmissionClient(address)


def _remember(job_ids: list[str]) -> None:
    known = json.loads(JOBS_FILE.read_text()) if JOBS_FILE.exists() else []
    JOBS_FILE.write_text(json.dumps(known + [j for j in job_ids if j not in known], indent=1))


def _known() -> list[str]:
    return json.loads(JOBS_FILE.read_text()) if JOBS_FILE.exists() else []


# what the Jobs API answers (HTTP 500) while no node's job agent has come up yet, e.g. just after
# `ray start --head`: the job was not created, so the same submission id can be tried again
AGENT_NOT_READY = "No available agent to submit job"


def _submit(client, agent_wait_s: float = 300.0, poll_s: float = 2.0, **job) -> str:
    """client.submit_job(**job), retried for up to agent_wait_s while the cluster has no job agent yet
    (120 s was not enough for a fresh head on a 2-CPU machine beside two trainings, 2026-12-24)."""
    t0 = time.time()
    while True:
        try:
            return client.submit_job(**job)
        except RuntimeError as err:
            if AGENT_NOT_READY not in str(err) or time.time() - t0 > agent_wait_s:
                raise
            print(f"no job agent up yet; retrying {job.get('submission_id')} in {poll_s:.0f} s", flush=True)
            time.sleep(poll_s)


def sweep(address: str, recipe: str, presets: list[str], seeds: list[int], name: str, extra: list[str],
          pip: bool = False, num_cpus: float = 1.0, output_root: str = "runs") -> list[str]:
    """Submit one job per (preset, seed); returns the job ids (= unique submission ids)."""
    if not (ROOT / recipe).exists():
        raise ValueError(f"recipe {recipe!r} not found under {ROOT}")
    client = _client(address)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    ids = []
    for preset in presets:
        for seed in seeds:
            rn = run_name(name, preset, seed)
            job_id = _submit(client, entrypoint=entrypoint(recipe, preset, seed, name, extra, output_root),
                             submission_id=f"{rn}-{stamp}", runtime_env=runtime_env(name, rn, pip),
                             metadata={"run": rn, "group": name}, entrypoint_num_cpus=num_cpus)
            ids.append(job_id)
            print(f"submitted {job_id}")
    _remember(ids)
    return ids


def wait(address: str, job_ids: list[str], timeout_s: float = 3600, poll_s: float = 2.0) -> dict:
    """Block until every job is terminal; prints each status and a failed job's log tail."""
    client = _client(address)
    status, t0 = {}, time.time()
    pending = list(job_ids)
    while pending and time.time() - t0 < timeout_s:
        for j in list(pending):
            s = str(client.get_job_status(j)).split(".")[-1]
            if s in TERMINAL:
                status[j] = s
                pending.remove(j)
                print(f"{j}: {s}")
                if s != "SUCCEEDED":
                    tail = "\n".join(client.get_job_logs(j).splitlines()[-20:])
                    print(f"--- log tail of {j} ---\n{tail}")
        if pending:
            time.sleep(poll_s)
    for j in pending:
        status[j] = "TIMEOUT"
    return status


def main(argv=None) -> int:
    """CLI entry point; returns the exit code (1 when a waited-for job did not succeed)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    extra = []
    if "--" in argv:
        i = argv.index("--")
        argv, extra = argv[:i], argv[i + 1:]
    p = argparse.ArgumentParser(prog="python -m cluster.submit", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    for cmd in ("sweep", "list", "logs", "wait", "stop"):
        s = sub.add_parser(cmd)
        s.add_argument("--address", default="http://127.0.0.1:8265", help="Ray dashboard / Jobs API address")
        if cmd == "sweep":
            s.add_argument("--recipe", required=True, help="recipe path in the repo, e.g. recipes/rabbit_ppo.py")
            s.add_argument("--presets", nargs="+", default=["default"])
            s.add_argument("--seeds", nargs="+", type=int, default=[0])
            s.add_argument("--name", required=True, help="W&B group and run-name prefix")
            s.add_argument("--pip", action="store_true", help="pip-install the project in the runtime env")
            s.add_argument("--num-cpus", type=float, default=1.0, help="CPUs reserved for each job's driver")
            s.add_argument("--wait", action="store_true", help="block until the jobs end")
            s.add_argument("--output-root", default="runs", help="run dirs go to OUTPUT_ROOT/<run name> "
                           "(use shared storage on a real cluster)")
        if cmd in ("logs", "stop"):
            s.add_argument("job_id")
        if cmd == "logs":
            s.add_argument("--follow", action="store_true")
        if cmd == "wait":
            s.add_argument("job_ids", nargs="*", help="default: every job submitted from this checkout")
            s.add_argument("--timeout", type=float, default=3600)
    a = p.parse_args(argv)
    if a.cmd == "sweep":
        ids = sweep(a.address, a.recipe, a.presets, a.seeds, a.name, extra, a.pip, a.num_cpus, a.output_root)
        if a.wait:
            return int(any(s != "SUCCEEDED" for s in wait(a.address, ids).values()))
        return 0
    client = _client(a.address)
    if a.cmd == "list":
        for job in client.list_jobs():
            print(f"{job.submission_id}\t{job.status}\t{job.entrypoint}")
    elif a.cmd == "logs":
        if a.follow:
            import asyncio  # noqa: PLC0415

            async def _follow():
                async for lines in client.tail_job_logs(a.job_id):
                    print(lines, end="")

            asyncio.run(_follow())
        else:
            print(client.get_job_logs(a.job_id))
    elif a.cmd == "wait":
        status = wait(a.address, a.job_ids or _known(), a.timeout)
        return int(any(s != "SUCCEEDED" for s in status.values()))
    elif a.cmd == "stop":
        print(f"stopped {a.job_id}: {client.stop_job(a.job_id)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
