"""Paper figure "Robustness test to external disturbances": horizontal pushes at the base over a
grid of forces x durations, started at chosen gait phases, while the speed command is held.

    python recipes/fig_force_push.py --robot rabbit --checkpoint results/rabbit_ppo/checkpoint_iter525.pt
    python recipes/fig_force_push.py ... --forces 40 --durations 0.15 --phases 0 --no-wandb   # smoke

Each (duration, phase) is one batched env whose worlds carry the forces (x `repeats` initial
states). A push starts at the first HL step after `warmup_s` where the world's gait phase reaches
the chosen phase (tsl_rl.rollout.PushAtPhase); survival is judged until `survive_s` after the
push ends; each survivor's recovery is the largest |v_avg - v_d| from `recover_s` after the push
ends, over `recover_window_s` (column v_err_recovered; nan when the episode fell or does not
last that long). Cells run in `workers` processes; finished cells are kept in
<out>/.force_push_<robot>.progress.jsonl, so a rerun of an interrupted grid resumes it with identical
results. Writes <out>/force_push_<robot>.csv (one row per episode), force_push_<robot>.png
(survival map per phase + speed traces of the longest pushes) and logs them to W&B.
"""

from dataclasses import asdict, dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import tyro  # noqa: E402

from envs import (  # noqa: E402
    EnvFactory,
    hl_period,
    make_config,
)
from tsl_rl import checkpoint as ckpt_io  # noqa: E402
from tsl_rl.cells import run_cells  # noqa: E402
from tsl_rl.experiment import run_policy
from tsl_rl.io import atomic_write  # noqa: E402
from tsl_rl.metrics import until_fall  # noqa: E402
from tsl_rl.report import log_figure_run  # noqa: E402
from tsl_rl.rollout import PushAtPhase  # noqa: E402
from tsl_rl.tables import file_sha256, write_table  # noqa: E402


@dataclass
class Config:
    """Push robustness grid."""

    robot: str = "rabbit"
    checkpoint: Path = Path("results/rabbit_ppo/checkpoint_iter525.pt")
    forces: tuple[float, ...] = (-80.0, -60.0, -40.0, -20.0, 0.0, 20.0, 40.0, 60.0)  # F_x [N]
    durations: tuple[float, ...] = (0.15, 0.5, 1.0, 2.0, 3.0)  # s
    phases: tuple[float, ...] = (0.0, 0.33, 0.66)  # gait phase at the push start
    repeats: int = 2  # initial states per (force, duration, phase)
    speed: float = 0.5  # commanded speed, held [m/s]
    warmup_s: float = 2.0
    survive_s: float = 3.0  # judged this long after the push ends
    recover_s: float = 3.0  # recovery measured from this long after the push ends ...
    recover_window_s: float = 2.0  # ... over this window (the episode runs to its end)
    seed: int = 900_001
    out: Path = Path("results/fig_force_push")
    workers: int = 1  # processes over the (duration, phase) cells; results do not depend on it
    wandb: bool = True
    wandb_online: bool = False

    def __post_init__(self):
        if not self.forces or not self.durations or not self.phases or self.repeats < 1:
            raise ValueError("need at least one force, duration and phase, and repeats >= 1")
        if self.workers < 1:
            raise ValueError(f"workers must be >= 1, got {self.workers}")
        if min(self.durations) < 0 or self.warmup_s < 0 or self.survive_s < 0 or self.recover_s < 0 \
                or self.recover_window_s <= 0:
            raise ValueError(f"durations, warmup_s, survive_s and recover_s must be >= 0 and recover_window_s > 0, "
                             f"got {self.durations}, {self.warmup_s}, {self.survive_s}, {self.recover_s}, "
                             f"{self.recover_window_s}")


def push_cell(checkpoint: str, robot: str, forces: list[float], duration: float, phase: float, repeats: int,
              speed: float, warmup_s: float, survive_s: float, seed: int, sha: str, recover_s: float = 3.0,
              recover_window_s: float = 2.0, env_overrides: dict | None = None, prepare=None) -> dict:
    """One (duration, phase): a batched env whose worlds carry `forces` -> episode rows and the v_avg traces.
    env_overrides go to run_policy (e.g. low_level); prepare(env), if given, runs on the base env before
    the rollout (probes that alter the env, e.g. its torque limits)."""
    after = max(survive_s, recover_s + recover_window_s)
    # the push waits after warmup_s for its gait phase: up to 0.91 s (2.3 steps) on Digit's grid of
    # 2026-12-22, where a 0.4 s allowance cut 6 survivors' recovery windows short (nan); 3 steps now
    wait = 3 * make_config(robot).gait.step_duration
    steps = int(np.ceil((warmup_s + wait + duration + after) / hl_period(robot))) + 1
    pushes = {}

    def hook(env):
        if prepare is not None:
            prepare(env)
        pushes["push"] = PushAtPhase(env, forces, duration, phase, warmup_s)
        return pushes["push"]

    logs, env, _ = run_policy(Path(checkpoint), robot, len(forces), seed, env_factory=EnvFactory,
                              on_step=hook, speed_range=(speed, speed), speed_resample_prob=0.0,
                              episode_steps=steps, **(env_overrides or {}))
    start = pushes["push"].start_s
    term = logs["terminated"][..., 0].astype(bool)
    t = np.arange(1, term.shape[0] + 1) * env.dt_hl
    v_err = np.abs(logs["info/v_avg"][..., 0] - speed)
    rows = []
    for i in range(len(forces)):
        judged = t <= start[i] + duration + survive_s + 1e-9
        fell_at = t[term[:, i]][0] if term[:, i].any() else np.nan
        t0 = start[i] + duration + recover_s
        window = (t >= t0 - 1e-9) & (t <= t0 + recover_window_s + 1e-9)
        recovered = (float(v_err[window, i].max()) if window.any() and not term[:, i].any()
                     and t[-1] >= t0 + recover_window_s - 1e-9 else float("nan"))
        rows.append({"robot": robot, "checkpoint": Path(checkpoint).name, "checkpoint_sha256": sha,
                     "force_n": float(forces[i]), "duration_s": float(duration), "phase": phase,
                     "repeat": i % repeats, "push_start_s": float(start[i]),
                     "survived": int(not term[judged, i].any() and np.isfinite(start[i])),
                     "t_fall_s": float(fell_at), "v_err_recovered": recovered})
    v = until_fall(logs["info/v_avg"][..., 0], term)
    return {"rows": rows, "trace": {"t": t.tolist(), "v": v.tolist(), "start": start.tolist(), "dur": duration}}


def main(cfg: Config) -> dict:
    ckpt_io.load(cfg.checkpoint)  # a missing or corrupt checkpoint fails here, before any worker starts
    cfg.out.mkdir(parents=True, exist_ok=True)
    sha = file_sha256(cfg.checkpoint)
    forces = np.repeat(np.asarray(cfg.forces, float), cfg.repeats)
    stem = f"force_push_{cfg.robot}"
    common = {"checkpoint": str(cfg.checkpoint), "robot": cfg.robot, "forces": forces.tolist(), "repeats": cfg.repeats,
              "speed": cfg.speed, "warmup_s": cfg.warmup_s, "survive_s": cfg.survive_s, "seed": cfg.seed,
              "sha": sha[:12], "recover_s": cfg.recover_s, "recover_window_s": cfg.recover_window_s}
    grid = [{**common, "duration": d, "phase": p} for p in cfg.phases for d in cfg.durations]
    cache = cfg.out / f".{stem}.progress.jsonl"  # finished cells; an interrupted grid resumes from it

    def report(i, cell, result):
        ok = np.mean([r["survived"] for r in result["rows"]])
        print(f"cell {i + 1}/{len(grid)} phase {cell['phase']} duration {cell['duration']} s: survived {ok:.0%}",
              flush=True)

    results = run_cells(push_cell, grid, cfg.workers, cache, {**common, "checkpoint_sha256": sha}, report)
    rows = [r for res in results for r in res["rows"]]
    tr = results[grid.index({**common, "duration": max(cfg.durations), "phase": cfg.phases[0]})]["trace"]
    traces = {"t": np.asarray(tr["t"]), "v": np.asarray(tr["v"], float), "start": np.asarray(tr["start"], float),
              "dur": tr["dur"]}
    pushed = [r for r in rows if r["force_n"] != 0.0]  # the 0 N column is the unpushed control
    for phase in cfg.phases:
        sel = [r["survived"] for r in pushed if r["phase"] == phase]
        print(f"phase {phase}: survived {np.mean(sel) if sel else float('nan'):.0%} of the pushes (0 N left out)")
    write_table(cfg.out / f"{stem}.csv", rows)

    fig, axes = plt.subplots(1, len(cfg.phases) + 1, figsize=(4.2 * (len(cfg.phases) + 1), 4), squeeze=False)
    for ax, phase in zip(axes[0], cfg.phases, strict=False):
        grid = np.array([[np.mean([r["survived"] for r in rows if r["phase"] == phase and r["force_n"] == f
                                   and r["duration_s"] == d]) for f in cfg.forces] for d in cfg.durations])
        ax.imshow(grid, origin="lower", cmap="RdYlGn", vmin=0, vmax=1, aspect="auto")
        for i in range(len(cfg.durations)):
            for j in range(len(cfg.forces)):
                ax.text(j, i, f"{grid[i, j]:.0%}", ha="center", va="center", fontsize=6)
        ax.set_xticks(range(len(cfg.forces)), [f"{f:g}" for f in cfg.forces], fontsize=7)
        ax.set_yticks(range(len(cfg.durations)), [f"{d:g}" for d in cfg.durations])
        ax.set_xlabel(r"$F_x$ [N] (0 N: no push, the control)")
        ax.set_ylabel("duration [s]")
        sel = [r["survived"] for r in pushed if r["phase"] == phase]
        pct = f"{np.mean(sel):.0%}" if sel else "-"
        ax.set_title(f"survival, push at phase {phase}: {pct} of the pushes", fontsize=9)
    ax = axes[0, -1]
    for i in range(0, len(forces), cfg.repeats):
        ax.plot(traces["t"], traces["v"][:, i], lw=1, label=f"{forces[i]:g} N")
    ax.axvspan(np.nanmin(traces["start"]), np.nanmin(traces["start"]) + traces["dur"], color="0.85")
    ax.axhline(cfg.speed, color="k", ls="--", lw=1)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(r"$\bar v_x$ [m/s]")
    ax.set_title(f"{traces['dur']} s pushes at phase {cfg.phases[0]}", fontsize=9)
    ax.legend(fontsize=6, ncol=2)
    ax.grid(alpha=0.3)
    fig.suptitle(f"{cfg.robot}: pushes at the base, v_d = {cfg.speed} m/s held ({cfg.checkpoint.name})")
    fig.tight_layout()
    atomic_write(cfg.out / f"{stem}.png", lambda tmp: fig.savefig(tmp, dpi=120, format="png"))
    plt.close(fig)
    summary = {"robot": cfg.robot,
               "survived_fraction_pushed": float(np.mean([r["survived"] for r in pushed])) if pushed else float("nan"),
               "survived_fraction_with_0N": float(np.mean([r["survived"] for r in rows])),
               "pushed_episodes": len(pushed), "episodes": len(rows)}
    print(summary)
    cache.unlink(missing_ok=True)  # the outputs now hold every cell
    if cfg.wandb:
        log_figure_run(f"fig_force_push_{cfg.robot}", {k: str(v) for k, v in asdict(cfg).items()}, summary,
                       {stem: cfg.out / f"{stem}.png"}, {"episodes": cfg.out / f"{stem}.csv"}, online=cfg.wandb_online)
    return {"rows": rows, "summary": summary}


if __name__ == "__main__":
    main(tyro.cli(Config, description=__doc__))
