"""Drive the task-space env at 33 Hz from an exported ONNX policy, with no torch and no TorchRL:
the deployment loop (what a robot's HL computer runs, with the simulator in place of the robot).

    python recipes/export_policy.py --checkpoint results/rabbit_ppo/checkpoint_iter525.pt --robot rabbit
    python recipes/run_exported.py --onnx runs/export/rabbit_checkpoint_iter525.onnx --robot rabbit --realtime

    python recipes/run_exported.py --onnx results/digit_ppo/digit_iter_000475.onnx --robot digit --speed-y 0.1

The loop: observation (N, 9) from the numpy core (envs/task_space_core.py; Digit:
envs/spatial_core.py, TSID included), one onnxruntime call (obs, h, c) -> (mean action, h, c), one
HL step; the recurrent state starts at zero and is zeroed where an episode ends (then that world is
reset). With --realtime each HL step waits for its 30 ms slot and the loop reports missed
deadlines. Prints speed tracking and falls. Flat ground, constant command.
"""

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import tyro

import envs
from envs.core import WorldsCore


@dataclass
class Config:
    """Exported-policy runtime loop."""

    onnx: Path
    robot: str = "rabbit"  # a task-space env: rabbit, rabbit_real, walker2d, digit
    worlds: int = 1
    steps: int = 300  # HL steps (300 = 9 s)
    speed: float = 0.5  # m/s, constant command
    speed_y: float = 0.0  # m/s, lateral command (digit only)
    seed: int = 900_001
    realtime: bool = False  # pace the loop at the HL rate (33.3 Hz)


def make_core(cfg: Config) -> WorldsCore:
    """The numpy core of cfg.robot's task-space env, flat ground, constant command."""
    common = dict(num_worlds=cfg.worlds, speed_range=(cfg.speed, cfg.speed), speed_resample_prob=0.0,
                  slope_range_deg=(0.0, 0.0))
    if envs.robot_traits(cfg.robot).lateral:
        return envs.make_core(cfg.robot, speed_range_y=(cfg.speed_y, cfg.speed_y), **common)
    if cfg.speed_y:
        raise ValueError(f"speed_y is a lateral command for 3D robots; {cfg.robot!r} is planar (got {cfg.speed_y})")
    return envs.make_core(cfg.robot, **common)


def run(cfg: Config, core: WorldsCore | None = None) -> dict:
    """Run the loop; returns actions (T, N, 4), observations (T, N, 9), v_avg (T, N), falls, and
    the number of missed 30 ms deadlines (realtime only)."""
    import onnxruntime  # noqa: PLC0415  (the export extra)

    if not cfg.onnx.is_file():
        raise ValueError(f"no ONNX file at {cfg.onnx}; export one with recipes/export_policy.py")
    sess = onnxruntime.InferenceSession(str(cfg.onnx))
    h_shape = [d for d in sess.get_inputs()[1].shape]
    layers, hidden = int(h_shape[0]), int(h_shape[2])
    if core is None:
        core = make_core(cfg)
    n = core.cfg.num_worlds
    core.seed_np(cfg.seed)
    obs = core.reset_np()
    h = np.zeros((layers, n, hidden), np.float32)
    c = np.zeros_like(h)
    actions, observations, v_avg, falls, missed = [], [], [], np.zeros(n, bool), 0
    t_next = time.perf_counter()
    for _ in range(cfg.steps):
        a, h, c = sess.run(None, {"obs": obs.astype(np.float32), "h": h, "c": c})
        obs, _, terminated, truncated, info = core.step_np(a)
        actions.append(a)
        observations.append(obs)
        v_avg.append(info["v_avg"][:, 0])
        falls |= terminated
        done = terminated | truncated
        if done.any():  # new episodes for the finished worlds, from a zero recurrent state
            h[:, done], c[:, done] = 0.0, 0.0
            obs = core.reset_np(done)
        if cfg.realtime:
            t_next += core.dt_hl
            wait = t_next - time.perf_counter()
            if wait > 0:
                time.sleep(wait)
            else:
                missed += 1
    return {"actions": np.array(actions), "observations": np.array(observations), "v_avg": np.array(v_avg),
            "falls": int(falls.sum()), "missed_deadlines": missed}


def main(cfg: Config) -> dict:
    out = run(cfg)
    k = min(len(out["v_avg"]), int(round(5.0 / 0.03)))
    summary = {"robot": cfg.robot, "speed": cfg.speed, "falls": out["falls"],
               "mean_v_avg_last5s": np.round(out["v_avg"][-k:].mean(0), 4).tolist(),
               "missed_deadlines": out["missed_deadlines"] if cfg.realtime else "n/a (not realtime)"}
    for key, val in summary.items():
        print(f"{key:>20}: {val}")
    return summary


if __name__ == "__main__":
    main(tyro.cli(Config, description=__doc__))
