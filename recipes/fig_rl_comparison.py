r"""Paper figure "Comparison of speed tracking performance with SOTA RL-based approaches": the
task-space HL policy (env `<robot>`) against the end-to-end joint-PD policy (env `<robot>_e2e`,
Siekmann et al. 2020 style) over one speed profile, with the per-speed variance of the
instantaneous velocity; for rabbit, walker2d and digit (v_y = 0). (The paper's HZD-RL curve is
out of scope.)

    python recipes/fig_rl_comparison.py --robot rabbit \
        --hl-checkpoints <ckpt> [<ckpt> ...] --e2e-checkpoints <ckpt> [<ckpt> ...] [--tag <name>]

Both policies run deterministically on the same worlds' seed with the STAIRS profile (0 to 1 m/s
in 0.25 m/s stairs held 3 s; `--profile sweep` for -1..1 m/s). Per commanded speed, after the
first `settle_s` of its stair: mean of v_avg (the env's average over the last T), RMSE of
v_avg - v_d, and the standard deviation of the instantaneous base velocity (finite difference of
the base position over one HL step; its variance is the paper's "speed variance"), over the
worlds alive there, pooled over the checkpoints of a method (e.g. one per training seed).
Writes <out>/rl_comparison_<robot>[_<tag>].csv (per method x speed), ..._trace.csv (v_d, v_avg,
instantaneous v of the first checkpoint's world 0 per step) and .png; logs to W&B. `--replot`
redraws the PNG from those two CSVs without simulating.
"""

from dataclasses import asdict, dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import tyro  # noqa: E402

from envs import (
    EnvFactory,
    episode_steps_for,  # noqa: E402
)
from envs.scenarios import STAIRS, SWEEP  # noqa: E402
from tsl_rl.experiment import run_policy
from tsl_rl.io import atomic_write  # noqa: E402
from tsl_rl.metrics import alive_mask
from tsl_rl.report import log_figure_run  # noqa: E402
from tsl_rl.tables import read_table, write_table  # noqa: E402

PROFILES = {"stairs": (STAIRS, 15.0), "sweep": (SWEEP, 9.0)}
METHODS = ("task_space", "end_to_end")


@dataclass
class Config:
    """HL vs end-to-end speed tracking."""

    robot: str = "rabbit"
    hl_checkpoints: tuple[Path, ...] = (Path("results/rabbit_ppo/checkpoint_iter525.pt"),)
    e2e_checkpoints: tuple[Path, ...] = (Path("results/fig_sample_efficiency/rabbit_end_to_end_s0_iter250.pt"),)
    profile: str = "stairs"  # stairs | sweep
    worlds: int = 5
    seed: int = 900_001
    settle_s: float = 1.0  # s after each command change left out
    out: Path = Path("results/fig_rl_comparison")
    tag: str = ""  # appended to the output names (e.g. the training budget of the pair)
    wandb: bool = True
    replot: bool = False  # redraw from <out>/rl_comparison_<robot>[_<tag>].csv and its _trace.csv

    def __post_init__(self):
        if self.profile not in PROFILES:
            raise ValueError(f"profile must be one of {sorted(PROFILES)}, got {self.profile!r}")
        if not self.hl_checkpoints or not self.e2e_checkpoints:
            raise ValueError("need at least one checkpoint per method")
        for p in () if self.replot else (*self.hl_checkpoints, *self.e2e_checkpoints):
            if not Path(p).exists():
                raise FileNotFoundError(f"checkpoint {p} does not exist")


def per_speed(runs: list[tuple[dict, float]], settle_s: float) -> list[dict]:
    """Per-speed rows pooled over rollouts [(logs, dt), ...]: every world of every checkpoint,
    after the first settle_s of each stair, before the world's fall."""
    pooled = {}
    for logs, dt in runs:
        v_cmd = logs["info/v_des"][..., 0]
        v_avg = logs["info/v_avg"][..., 0]
        x = logs["info/base_pos"][..., 0]
        v_inst = np.diff(x, axis=0, prepend=x[:1]) / dt
        alive = alive_mask(logs["terminated"][..., 0])
        t = np.arange(len(v_cmd)) * dt
        change = np.r_[0, np.flatnonzero(np.diff(v_cmd[:, 0]) != 0) + 1]
        since = t - t[change[np.searchsorted(change, np.arange(len(t)), side="right") - 1]]
        for v in sorted(set(np.round(v_cmd[:, 0], 6))):
            use = (np.abs(v_cmd - v) < 1e-6) & alive & (since[:, None] >= settle_s) & (since[:, None] > 0)
            use[0] = False  # no finite difference at the first step
            acc = pooled.setdefault(float(v), ([], []))
            acc[0].extend(v_avg[use])
            acc[1].extend(v_inst[use])
    rows = []
    for v, (va, vi) in sorted(pooled.items()):
        va, vi = np.array(va), np.array(vi)
        n = len(va)
        rows.append({"v_cmd": v, "samples": n, "v_avg_mean": float(va.mean()) if n else np.nan,
                     "rmse": float(np.sqrt(np.mean((va - v) ** 2))) if n else np.nan,
                     "v_inst_std": float(vi.std()) if n else np.nan, "v_inst_var": float(vi.var()) if n else np.nan})
    return rows


def simulate(cfg: Config) -> tuple[list[dict], dict]:
    """The per-speed table (per_speed, per method) and world 0's trace of each method's first
    checkpoint: {method: (dt, v_des, v_avg, v_inst)}."""
    profile, seconds = PROFILES[cfg.profile]
    table, traces = [], {}
    for method, name, cks in (("task_space", cfg.robot, cfg.hl_checkpoints),
                              ("end_to_end", f"{cfg.robot}_e2e", cfg.e2e_checkpoints)):
        steps = episode_steps_for(seconds, name)
        runs, falls = [], 0
        for ck in cks:
            logs, env, _ = run_policy(ck, name, cfg.worlds, cfg.seed, env_factory=EnvFactory,
                                      speed_profile=profile, episode_steps=steps)
            runs.append((logs, env.dt_hl))
            falls += int(logs["terminated"][..., 0].any(0).sum())
        for r in per_speed(runs, cfg.settle_s):
            table.append({"method": method, "checkpoints": len(cks), "worlds": len(cks) * cfg.worlds,
                          "falls": falls, **r})
        logs, dt = runs[0]
        x = logs["info/base_pos"][:, 0, 0]
        traces[method] = (dt, logs["info/v_des"][:, 0, 0], logs["info/v_avg"][:, 0, 0],
                          np.diff(x, prepend=x[:1]) / dt)
    return table, traces


def read_back(stem: Path) -> tuple[list[dict], dict]:
    """The table and traces of `simulate` from the CSVs main wrote at `stem`."""
    for path in (stem.with_suffix(".csv"), Path(f"{stem}_trace.csv")):
        if not path.is_file():
            raise FileNotFoundError(f"--replot needs {path}; run the comparison first")
    table = read_table(stem.with_suffix(".csv"))
    rows = read_table(Path(f"{stem}_trace.csv"))
    traces = {}
    for m in METHODS:
        rs = [r for r in rows if r["method"] == m]
        t = np.array([r["t"] for r in rs])
        dt = (t[-1] - t[0]) / (len(t) - 1)  # the CSV's times are rounded to 0.1 ms
        traces[m] = (float(dt), *(np.array([r[k] for r in rs]) for k in ("v_des", "v_avg", "v_inst")))
    return table, traces


def plot(robot: str, table: list[dict], traces: dict, path: Path) -> None:
    """World 0's speeds against time, and per commanded speed each method's RMSE of v_avg and
    variance of the instantaneous speed."""
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.2))
    colors = dict(zip(METHODS, ("tab:blue", "tab:red"), strict=True))
    for m, (dt, vd, va, vi) in traces.items():
        t = np.arange(len(vd)) * dt
        axes[0].plot(t, vi, color=colors[m], alpha=0.25, lw=0.8)
        axes[0].plot(t, va, color=colors[m], label=rf"{m}: $\bar v_x$ (thin: instantaneous $v_x$)")
    dt, vd = traces["task_space"][0], traces["task_space"][1]
    axes[0].plot(np.arange(len(vd)) * dt, vd, "k--", label=r"command $v_x^d$")
    axes[0].set(xlabel="t [s]", ylabel=r"$v_x$ [m/s]", title="world 0")
    axes[0].legend(fontsize=7)
    width = 0.1
    for j, m in enumerate(colors):
        rs = [r for r in table if r["method"] == m]
        xs = np.array([r["v_cmd"] for r in rs])
        axes[1].bar(xs + (j - 0.5) * width, [r["rmse"] for r in rs], width, color=colors[m], label=m)
        axes[2].bar(xs + (j - 0.5) * width, [r["v_inst_var"] for r in rs], width, color=colors[m], label=m)
    axes[1].set(xlabel=r"commanded $v_x^d$ [m/s]", ylabel=r"RMSE of $\bar v_x$ [m/s]",
                title="tracking error per speed")
    axes[2].set(xlabel=r"commanded $v_x^d$ [m/s]", ylabel=r"variance of instantaneous $v_x$ [m$^2$/s$^2$]",
                title="speed variance per speed")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[1].legend()
    first = {m: next(r for r in table if r["method"] == m) for m in colors}
    fig.suptitle(f"{robot}: task-space HL vs end-to-end joint-PD ({int(first['task_space']['checkpoints'])} / "
                 f"{int(first['end_to_end']['checkpoints'])} checkpoints, "
                 f"{int(first['task_space']['worlds'])} / {int(first['end_to_end']['worlds'])} worlds; falls: "
                 + ", ".join(f"{m} {int(first[m]['falls'])}" for m in colors) + ")")
    fig.tight_layout()
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    plt.close(fig)


def main(cfg: Config) -> dict:
    stem = cfg.out / (f"rl_comparison_{cfg.robot}" + (f"_{cfg.tag}" if cfg.tag else ""))
    if cfg.replot:
        table, traces = read_back(stem)
    else:
        table, traces = simulate(cfg)
        cfg.out.mkdir(parents=True, exist_ok=True)
        write_table(stem.with_suffix(".csv"), table)
        trace_rows = [{"method": m, "t": round(k * dt, 4), "v_des": float(vd[k]), "v_avg": float(va[k]),
                       "v_inst": float(vi[k])} for m, (dt, vd, va, vi) in traces.items() for k in range(len(vd))]
        write_table(Path(f"{stem}_trace.csv"), trace_rows)
    plot(cfg.robot, table, traces, stem.with_suffix(".png"))
    for r in table:
        print({k: (round(v, 4) if isinstance(v, float) else v) for k, v in r.items()})
    if cfg.wandb:
        config = {k: str(v) for k, v in asdict(cfg).items()}
        if cfg.replot:  # the checkpoints given did not make the CSVs the figure is drawn from
            config = {k: v for k, v in config.items() if not k.endswith("checkpoints")} | {
                "replot_of": str(stem.with_suffix(".csv"))}
        log_figure_run(stem.name, config, {},
                       {"rl_comparison": stem.with_suffix(".png")},
                       {"per_speed": stem.with_suffix(".csv")})
    return {"table": table}


if __name__ == "__main__":
    main(tyro.cli(Config, description=__doc__))
