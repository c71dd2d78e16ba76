"""Export a trained HL actor to TorchScript (.ts) and ONNX (.onnx) for deployment loops.

    python recipes/export_policy.py --checkpoint results/rabbit_ppo/checkpoint_iter525.pt --robot rabbit

The exported module maps (obs (B, 9), h, c) -> (mean action (B, 4), h, c); start every episode
from h = c = 0 (shapes (layers, B, hidden)). See tsl_rl/export.py. Checks both files against the
native actor on a short deterministic rollout and prints the largest action difference.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import tyro
from torchrl.envs import ExplorationType, set_exploration_type

import tsl_rl
from envs import EnvFactory
from tsl_rl import checkpoint as ckpt_io
from tsl_rl.export import DeployedActor, export
from tsl_rl.observation import ACTION_NAMES, OBS_NAMES
from tsl_rl.policy import PolicyConfig
from tsl_rl.train import TrainingEnvFactory, load_actor


@dataclass
class Config:
    """Policy export."""

    checkpoint: Path
    robot: str = ""  # registered env; "" = the one the checkpoint was trained on (a mismatch is an error)
    out: Path = Path("runs/export")
    check_steps: int = 100  # HL steps of the native-vs-exported check
    onnx: bool = True


def compare(actor, paths: dict, env, steps: int, seed: int = 0) -> dict:
    """Largest |action difference| of the exported files vs the native actor along a rollout
    (recurrent state carried, reset to zero where an episode ends)."""
    import onnxruntime  # noqa: PLC0415  (optional: the export extra)

    ts = torch.jit.load(str(paths["torchscript"]))
    sess = onnxruntime.InferenceSession(str(paths["onnx"])) if "onnx" in paths else None
    n = env.batch_size.numel()
    h, c = DeployedActor(actor).initial_state(n)
    ho, co = h.numpy(), c.numpy()
    err = {"torchscript": 0.0, "onnx": 0.0}
    env.set_seed(seed)
    td = env.reset()
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        for _ in range(steps):
            td = actor(td)
            a_ts, h, c = ts(td["observation"], h, c)
            err["torchscript"] = max(err["torchscript"], float((a_ts - td["action"]).abs().max()))
            if sess is not None:
                a_on, ho, co = sess.run(None, {"obs": td["observation"].numpy(), "h": ho, "c": co})
                err["onnx"] = max(err["onnx"], float(np.abs(a_on - td["action"].numpy()).max()))
            out, td = env.step_and_maybe_reset(td)
            done = out["next", "done"].view(-1)
            h[:, done], c[:, done] = 0.0, 0.0
            ho[:, done.numpy()], co[:, done.numpy()] = 0.0, 0.0
    return err


def deployment_metadata(robot: str, base_env, checkpoint, ck: dict, obs_dim: int) -> dict:
    """What a deployment loop needs to know about an exported actor: the env it was trained on,
    the names and order of its inputs and outputs, the action bounds, the HL rate, and the source
    checkpoint (path, sha256, iteration, samples) and the project versions that trained and exported
    it ("unknown" for checkpoints older than the version field)."""
    import hashlib  # noqa: PLC0415

    act_dim = base_env.action_spec.shape[-1]  # the spec is batched over worlds: one world's bounds
    low = base_env.action_spec.space.low.reshape(-1, act_dim)[0]
    high = base_env.action_spec.space.high.reshape(-1, act_dim)[0]
    task_space = obs_dim == len(OBS_NAMES) and low.numel() == len(ACTION_NAMES)
    return {"robot": robot,
            "observation": list(OBS_NAMES) if task_space else [f"obs_{i}" for i in range(obs_dim)],
            "action": list(ACTION_NAMES) if task_space else [f"action_{i}" for i in range(low.numel())],
            "action_low": [float(x) for x in low], "action_high": [float(x) for x in high],
            "hl_rate_hz": 1.0 / float(base_env.dt_hl), "checkpoint": str(checkpoint),
            "checkpoint_sha256": hashlib.sha256(Path(checkpoint).read_bytes()).hexdigest(),
            "iteration": int(ck.get("iteration", -1)), "frames": int(ck.get("frames", -1)),
            "trained_with": str(ck.get("tsl_rl_version", "unknown")), "exported_with": tsl_rl.__version__}


def main(cfg: Config) -> dict:
    ck = ckpt_io.load(cfg.checkpoint)
    robot = ckpt_io.resolve_env(cfg.checkpoint, cfg.robot, ck)
    pcfg = PolicyConfig(**ck["config"]["policy"])
    env = TrainingEnvFactory(EnvFactory(robot, num_worlds=3, episode_steps=40), pcfg)()
    actor, _ = load_actor(str(cfg.checkpoint), env.observation_spec["observation"].shape[-1], env.base_env.action_spec)
    obs_dim = env.observation_spec["observation"].shape[-1]
    paths = export(actor, cfg.out / f"{robot}_{cfg.checkpoint.stem}", obs_dim, onnx=cfg.onnx,
                   metadata=deployment_metadata(robot, env.base_env, cfg.checkpoint, ck, obs_dim))
    err = compare(actor, paths, env, cfg.check_steps)
    for k, p in paths.items():
        print(f"{k:>11}: {p}  (max |action - native| over {cfg.check_steps} steps: {err[k]:.2e})")
    return {"paths": paths, "max_abs_err": err}


if __name__ == "__main__":
    main(tyro.cli(Config, description=__doc__))
