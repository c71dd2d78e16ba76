"""Cluster submission on loopback only: a Ray head on 127.0.0.1 started and stopped here."""

import os
import shlex
import socket
import subprocess
import sys
import tempfile
import time

import pytest
import torch

from cluster import submit

RAY_ENV = {**os.environ, "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0", "RAY_AUTH_MODE": "disabled",
           "RAY_USAGE_STATS_ENABLED": "0"}


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture()
def ray_head(tmp_path):
    pytest.importorskip("ray")
    port, dash = _free_port(), _free_port()
    ray = [sys.executable, "-m", "ray.scripts.scripts"]
    subprocess.run([*ray, "start", "--head", "--node-ip-address", "127.0.0.1", "--port", str(port),
                    "--dashboard-host", "127.0.0.1", "--dashboard-port", str(dash), "--num-cpus", "2",
                    "--temp-dir", tempfile.mkdtemp(prefix="ray", dir="/tmp")],  # short: AF_UNIX path limit
                   check=True, env=RAY_ENV, capture_output=True)
    address = f"http://127.0.0.1:{dash}"
    for _ in range(60):  # the Jobs API comes up a little after the head
        try:
            submit._client(address).list_jobs()
            break
        except Exception:  # noqa: BLE001  (any connection error: retry until the deadline)
            time.sleep(1)
    yield address
    subprocess.run([*ray, "stop", "--force"], env=RAY_ENV, capture_output=True)


def test_sweep_through_ray_jobs(ray_head, tmp_path, capsys):
    out = tmp_path / "out"
    ids = submit.sweep(ray_head, "recipes/rabbit_ppo.py", ["smoke", "no_such_preset"], [0, 1], "ci",
                       extra=[], num_cpus=0.5, output_root=str(out))
    assert len(ids) == 4 and len(set(ids)) == 4
    status = submit.wait(ray_head, ids, timeout_s=900)
    printed = capsys.readouterr().out
    for job, s in status.items():
        assert s == ("SUCCEEDED" if "-smoke-" in job else "FAILED"), (job, s, printed[-3000:])
    assert "--- log tail of ci-no_such_preset-s0" in printed
    for seed in (0, 1):
        run = out / submit.run_name("ci", "smoke", seed)
        assert (run / "metrics.csv").exists() and list((run / "checkpoints").glob("iter_*.pt"))


def test_submit_waits_for_the_job_agent_and_raises_other_errors():
    """Just after `ray start --head` the Jobs API answers 500 "No available agent" (seen in CI);
    the submitter retries that with the same submission id, and raises any other error at once."""
    class Client:
        def __init__(self, errors):
            self.errors, self.calls = list(errors), []

        def submit_job(self, **job):
            self.calls.append(job["submission_id"])
            if self.errors:
                raise self.errors.pop(0)
            return job["submission_id"]

    not_ready = RuntimeError("Request failed with status code 500: No available agent to submit job, please try "
                             "again later..")
    client = Client([not_ready, not_ready])
    assert submit._submit(client, poll_s=0.0, submission_id="a-1", entrypoint="x") == "a-1"
    assert client.calls == ["a-1"] * 3
    with pytest.raises(RuntimeError, match="status code 400"):
        submit._submit(Client([RuntimeError("Request failed with status code 400: bad")]), poll_s=0.0,
                       submission_id="b", entrypoint="x")
    with pytest.raises(RuntimeError, match="No available agent"):  # not forever
        submit._submit(Client([not_ready] * 100), agent_wait_s=0.0, poll_s=0.0, submission_id="c", entrypoint="x")


def test_entrypoint_matches_templates():
    """The templates run the main job (Digit) with the submitter's command, and that command parses
    into the Ray collector setup they intend."""
    cmd = submit.entrypoint("recipes/digit_ppo.py", "default", 0, "digit", output_root="/shared/runs")
    for template in ("cluster/slurm_ray.sbatch", "cluster/kuberay_rayjob.yaml"):
        text = open(template).read()
        assert cmd in text, (template, cmd)
    import digit_ppo  # noqa: PLC0415

    cfg = digit_ppo.parse([*shlex.split(cmd)[2:], "--collector", "ray", "--ray-address", "auto", "--workers", "64"])
    assert cfg.resume == "auto" and cfg.train.log.run_dir == "/shared/runs/digit-default-s0"
    assert (cfg.train.collector.backend, cfg.train.collector.workers) == ("ray", 64)


def test_dockerfile_and_volume_are_the_ones_the_rayjob_names():
    """The image and the claim the RayJob uses exist, and the image installs as the README does
    (CPU torch 2.13.0 first, then the project). Not built here: no container registry is reachable."""
    import yaml  # noqa: PLC0415

    job = yaml.safe_load(open("cluster/kuberay_rayjob.yaml"))
    head = job["spec"]["rayClusterSpec"]["headGroupSpec"]["template"]["spec"]
    assert head["containers"][0]["image"] == "tsl-rl:latest"
    pvc = yaml.safe_load(open("cluster/pvc.yaml"))
    assert pvc["kind"] == "PersistentVolumeClaim" and "ReadWriteMany" in pvc["spec"]["accessModes"]
    assert head["volumes"][0]["persistentVolumeClaim"]["claimName"] == pvc["metadata"]["name"]
    docker = open("cluster/Dockerfile").read()
    assert docker.index("pip install torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu") < docker.index(
        'pip install -e ".[ray]"')
    for path in ("pyproject.toml", "setup.py", "tsl_rl", "envs", "recipes"):
        assert f"COPY {path}" in docker or f" {path} " in docker, path


def test_templates_parse():
    import yaml

    subprocess.run(["bash", "-n", "cluster/slurm_ray.sbatch"], check=True)
    job = yaml.safe_load(open("cluster/kuberay_rayjob.yaml"))
    assert job["apiVersion"] == "ray.io/v1" and job["kind"] == "RayJob"
    spec = job["spec"]
    assert {"entrypoint", "rayClusterSpec"} <= set(spec)
    assert "headGroupSpec" in spec["rayClusterSpec"] and spec["rayClusterSpec"]["workerGroupSpecs"]
    launcher = yaml.safe_load(open("cluster/ray_cluster.yaml"))
    assert {"cluster_name", "provider", "available_node_types", "head_node_type"} <= set(launcher)


def test_collector_workers_spread_over_two_nodes():
    """Two raylets on this machine: the Ray collector's workers land on both, and after a learner
    update both hold exactly the learner's weights (parameters and normalization buffers)."""
    ray = pytest.importorskip("ray")
    from ray.cluster_utils import Cluster
    from tensordict.nn import TensorDictSequential

    from envs import EnvFactory
    from tsl_rl.collect import CollectorConfig, make_collector
    from tsl_rl.policy import ActorCritic, PolicyConfig
    from tsl_rl.train import TrainingEnvFactory

    os.environ.update({k: RAY_ENV[k] for k in ("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "RAY_AUTH_MODE",
                                               "RAY_USAGE_STATS_ENABLED")})
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "node_ip_address": "127.0.0.1"})
    cluster.add_node(num_cpus=1, node_ip_address="127.0.0.1")
    try:
        here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
        ray.init(address=cluster.address, runtime_env={"env_vars": {"PYTHONPATH": here}}, log_to_driver=False)
        pcfg = PolicyConfig(hidden=8, layers=1)
        factory = TrainingEnvFactory(EnvFactory("rabbit", num_worlds=1), pcfg)
        ac = ActorCritic(pcfg, 9, factory().action_spec)
        actor, critic = ac.actor, ac.critic
        col = make_collector(CollectorConfig(backend="ray", workers=2, ray_address=cluster.address,
                                             ray_cpus_per_worker=0.5, ray_memory_mb=256, ray_start_timeout_s=120),
                             factory, TensorDictSequential(actor, critic), frames_per_batch=8, total_frames=80)
        it = iter(col)
        next(it)
        policy = TensorDictSequential(actor, critic)
        with torch.no_grad():
            for p in policy.parameters():
                p.add_(0.25)
        col.update_policy_weights_()
        batch = next(it)
        assert batch.numel() == 8
        local = {k: v.clone() for k, v in policy.state_dict().items()}
        for rc in col.remote_collectors:
            remote = ray.get(rc.state_dict.remote())["policy_state_dict"]
            assert set(remote) == set(local)
            for k, v in local.items():
                assert torch.equal(remote[k], v), k
        actors = [a for a in ray._private.state.actors().values()
                  if a["State"] == "ALIVE" and "Collector" in a.get("ActorClassName", a.get("ClassName", ""))]
        nodes = {a["Address"]["NodeID"] for a in actors}
        col.shutdown()
        assert len(actors) == 2 and len(nodes) == 2, actors
    finally:
        ray.shutdown()
        cluster.shutdown()


def test_jobs_take_the_submitters_wandb_mode(monkeypatch):
    monkeypatch.delenv("WANDB_MODE", raising=False)
    assert submit.runtime_env("g", "r")["env_vars"]["WANDB_MODE"] == "offline"  # offline by default
    monkeypatch.setenv("WANDB_MODE", "online")
    assert submit.runtime_env("g", "r")["env_vars"]["WANDB_MODE"] == "online"
    assert "--resume auto" in submit.entrypoint("recipes/digit_ppo.py", "default", 1, "digit")
