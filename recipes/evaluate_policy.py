"""Evaluate a trained HL policy on a speed profile: SWEEP (-1..1 m/s, step changes; the default),
STAIRS (0..1 m/s in 0.25 m/s stairs of 3 s) or AGGRESSIVE (envs/scenarios.py).

    python recipes/evaluate_policy.py --checkpoint runs/rabbit_ppo/checkpoints/iter_000400.pt --robot rabbit
    python recipes/evaluate_policy.py --checkpoint <ckpt> --profile STAIRS --settle-steps 50 --seed 424242

Deterministic policy (mean action), `worlds` initial states from `seed` (not a training seed), on
the checkpoint's training slope range (one slope per world, in the summary) unless --slope-deg
sets one for all (0: flat).
Prints speed RMSE (e_vx = v_avg - v_d over each world's episode until a fall; also "settled",
without the 0.75 s after each command change) and falls; writes
<out>/<name>.csv (time, command, every world's v_avg, world 0's actions), .png, and
<name>_gait.csv (per world: tsl_rl.metrics.gait_diagnostics; means printed as gait/*) and
<name>_summary.json (what is printed). The episode lasts the profile (SWEEP 9 s, STAIRS 15 s).
With --dump, also <name>_trajectory.npz: every LL tick (states, torques, task-space references
and actuals, contacts) and the HL logs, schema in envs/trajectory.py (the planar envs then run
the reference Python low level, the same rollout as the fast one).
"""

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import tyro

import envs
from envs import EnvFactory, scenarios
from envs.randomization import RandomizationConfig
from envs.trajectory import TrajectoryRecorder
from tsl_rl import checkpoint as ckpt_io
from tsl_rl.experiment import run_policy
from tsl_rl.io import atomic_write_text
from tsl_rl.metrics import alive_mask, commanded_speed, gait_diagnostics, mean_ci95, settled_mask, speed_rmse
from tsl_rl.plots import tracking_and_actions_plot
from tsl_rl.tables import write_table


@dataclass
class Config:
    """Policy evaluation."""

    checkpoint: Path
    robot: str = ""  # registered env; "" = the one the checkpoint was trained on (a mismatch is an error)
    worlds: int = 5
    seed: int = 900_001
    settle_steps: int = 25  # HL steps after each command change left out of the settled RMSE
    # evaluate under another LL without retraining; "" = the env's default (planar: "fast" C FL,
    # or "reference", "idqp"; digit: "compiled" C++ TSID, or "python")
    low_level: str = ""
    # the compiled TSID's QP solver (digit: "proxqp" or "eiquadprog", TSIDConfig.compiled_qp); "" = the default
    compiled_qp: str = ""
    out: Path = Path("results/eval")  # output folder
    name: str = ""  # output stem; default <robot>_<checkpoint stem>
    dump: bool = False  # write <out>/<name>_trajectory.npz (envs/trajectory.py)
    randomize: bool = False  # evaluate under domain randomization (envs/randomization.py defaults)
    profile: str = "SWEEP"  # one of PROFILES (envs/scenarios.py)
    # deg, every world on this slope (0: flat, the paper's condition for SWEEP and STAIRS); None:
    # the checkpoint's training env's slope range, one slope per world drawn from the seed (Digit:
    # 0..10 deg; the planar recipes: their env's default, flat)
    slope_deg: float | None = None

    def __post_init__(self):
        if self.profile not in PROFILES:
            raise ValueError(f"profile must be one of {sorted(PROFILES)}, got {self.profile!r}")
        if self.worlds < 1 or self.settle_steps < 0:
            raise ValueError(f"need worlds >= 1 and settle_steps >= 0, got {self.worlds}, {self.settle_steps}")


# profile -> seconds it lasts (the last command is held as long as the ones before it)
PROFILES = {"SWEEP": 9.0, "STAIRS": 15.0, "AGGRESSIVE": 9.0}


def main(cfg: Config) -> dict:
    cfg = dataclasses.replace(cfg, robot=ckpt_io.resolve_env(cfg.checkpoint, cfg.robot))
    over = {"randomization": RandomizationConfig(enabled=True)} if cfg.randomize else {}
    if cfg.slope_deg is not None:
        over["slope_range_deg"] = (cfg.slope_deg, cfg.slope_deg)
    base = envs.make_config(cfg.robot)
    if hasattr(base, "low_level"):  # task-space envs
        low_level = cfg.low_level or base.low_level
        if cfg.dump:  # the planar C path has no per-tick hook
            low_level = envs.per_tick_low_level(low_level)
        over["low_level"] = low_level
    over.update(envs.compiled_qp_overrides(cfg.robot, cfg.compiled_qp))
    recorder = {}

    def attach(base_env):
        recorder["rec"] = TrajectoryRecorder(base_env)

    steps = envs.episode_steps_for(PROFILES[cfg.profile], cfg.robot)
    logs, base_env, ck = run_policy(cfg.checkpoint, cfg.robot, cfg.worlds, cfg.seed, env_factory=EnvFactory,
                                    speed_profile=getattr(scenarios, cfg.profile), episode_steps=steps,
                                    on_step=attach if cfg.dump else None, **over)
    term = logs["terminated"][..., 0]
    task_space = hasattr(base_env.cfg, "gait")  # the HL env (its observation is s); else an end-to-end env
    # every env's info (base-position window, command), as the periodic evaluation reads it; never the
    # observation, which may carry observation noise (--randomize)
    v_cmd = commanded_speed(logs)
    rmse, settled = speed_rmse(logs), speed_rmse(logs, cfg.settle_steps)
    summary = {"checkpoint": str(cfg.checkpoint), "seed": cfg.seed, "profile": cfg.profile,
               "settle_steps": cfg.settle_steps, "randomized": cfg.randomize,
               "slope_deg_per_world": np.round(np.rad2deg(base_env.alpha), 3).tolist(),
               **({"compiled_qp": base_env.cfg.tsid.compiled_qp} if hasattr(base_env.cfg, "tsid") else {}),
               "iteration": ck["iteration"],
               "frames": ck["frames"],
               "wall_min": ck.get("wall_s", float("nan")) / 60, "falls": int(term.any(0).sum()),
               "fell_per_world": term.any(0).astype(int).tolist(),
               "speed_rmse_per_world": np.round(rmse, 4).tolist(), "speed_rmse_max": float(np.nanmax(rmse)),
               "speed_rmse_settled_per_world": np.round(settled, 4).tolist(),
               "speed_rmse_settled_max": float(np.nanmax(settled)),
               "speed_rmse_settled_mean_ci95": np.round(mean_ci95(settled), 4).tolist()}
    # gait diagnostics need a task-space env's gait (an end-to-end env has no touchdown clock): nan there
    gait = (gait_diagnostics(logs, base_env.dt_hl, base_env.cfg.gait.step_duration, base_env.cfg.episode.ticks_per_step,
                             cfg.settle_steps) if task_space else [])
    for key in ("step_length_mean_m", "step_duration_mean_s", "max_slip_m", "saturated_tick_fraction",
                "speed_var_settled"):
        vals = np.array([g[key] for g in gait], dtype=float)
        summary[f"gait/{key}"] = float(vals[np.isfinite(vals)].mean()) if np.isfinite(vals).any() else float("nan")
    if cfg.randomize:
        for key in ("dr_mass_scale", "dr_friction", "dr_torque_scale"):
            summary[key] = np.round(logs[f"info/{key}"][0, :, 0], 4).tolist()
    for k, v in summary.items():
        print(f"{k:>22}: {v}")
    dt = base_env.dt_hl
    n = len(v_cmd)
    t = np.arange(1, n + 1) * dt
    v = logs["info/v_avg"][..., 0]
    a = logs["action"][:, 0]
    stem = cfg.name or f"{cfg.robot}_{cfg.checkpoint.stem}"
    # the HL actions, or an end-to-end policy's motor targets a0 .. a(nj-1)
    names = ("p_sw_x", "p_sw_y", "pitch", "dh") if task_space else tuple(f"a{j}" for j in range(a.shape[1]))
    header = "t_s,v_cmd," + ",".join(f"v_avg_{i}" for i in range(cfg.worlds)) + "," + ",".join(names)
    rows = [",".join(f"{x:.5f}" for x in (t[k], v_cmd[k, 0], *v[k], *a[k])) for k in range(n)]
    if gait:
        write_table(cfg.out / f"{stem}_gait.csv", gait)
    if cfg.dump:
        summary["trajectory"] = str(recorder["rec"].save(cfg.out / f"{stem}_trajectory.npz", logs))
        print(f"wrote {summary['trajectory']}")
    # the settled RMSE's steps (before a fall, world 0's count): a profile whose commands last about
    # the settle time (SWEEP) leaves almost none, and the title says so
    n_settled = int((settled_mask(v_cmd, cfg.settle_steps) & alive_mask(term))[:, 0].sum())
    atomic_write_text(cfg.out / f"{stem}.csv", header + "\n" + "\n".join(rows) + "\n")
    atomic_write_text(cfg.out / f"{stem}_summary.json", json.dumps(summary, indent=1) + "\n")
    title = (f"{cfg.robot}: policy {cfg.checkpoint.stem} ({ck['frames']:,} samples), {cfg.profile}, "
             f"falls {summary['falls']} of {cfg.worlds}\n"
             f"worst world: RMSE {np.nanmax(rmse):.3f}, settled {np.nanmax(settled):.3f} m/s "
             f"(settled: >= {cfg.settle_steps} steps after a change, {n_settled} of {n} in world 0)")
    tracking_and_actions_plot(t, v_cmd[:, 0], v, a, names, cfg.out / f"{stem}.png", title)
    return summary


if __name__ == "__main__":
    main(tyro.cli(Config, description=__doc__))
