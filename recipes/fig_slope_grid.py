"""Paper figure "Robustness ... terrain slope and target speed": RMSE of v_avg against the command
over a grid of commanded speeds x ground slopes, several episodes per cell; for Digit also over
lateral commands v_y^d (one heatmap of v_x RMSE and one of v_y RMSE per v_y^d).

    python recipes/fig_slope_grid.py --robot rabbit --checkpoint results/rabbit_ppo/checkpoint_iter525.pt
    python recipes/fig_slope_grid.py --robot digit --checkpoint <ckpt> --slopes -10 -5 0 5 10 \
        --speeds-y -0.5 -0.25 0 0.25 0.5                        # the paper's Digit grid
    python recipes/fig_slope_grid.py ... --speeds 0.5 --slopes 0 5 --episodes 1 --seconds 1 --no-wandb  # smoke

Each cell is one batched env with `episodes` worlds (initial states from `seed`), constant command
and slope, deterministic policy, FL low level. RMSE is over each episode's steps before its fall,
without the first `settle_s` (start-up from standing); a cell's RMSE is the mean over its episodes
that lived past settle_s (blank where none did); cells where every episode fell are hatched grey,
without a colour, and the cells CSV also gives the RMSE over the episodes that did not fall
(`rmse_vx_survivors`, `rmse_vy_survivors`). `--replot` redraws from the committed episode CSV.
Policies trained on flat ground only (slope_max_deg = 0) meet every non-zero slope outside their
training distribution.
Cells run in `workers` processes; each finished cell is kept in <out>/.slope_grid_<robot>.progress.jsonl,
so a rerun of an interrupted grid (same settings and checkpoint) resumes it with identical results.
Writes <out>/slope_grid_<robot>.csv (one row per episode: tsl_rl.tables.episode_table),
slope_grid_<robot>_cells.csv and slope_grid_<robot>.png (RMSE heatmap, falls marked), and logs
them to W&B.
"""

from dataclasses import asdict, dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import tyro  # noqa: E402

from envs import EnvFactory, compiled_qp_overrides, episode_steps_for, robot_traits  # noqa: E402
from tsl_rl import checkpoint as ckpt_io  # noqa: E402
from tsl_rl.cells import run_cells  # noqa: E402
from tsl_rl.experiment import run_policy
from tsl_rl.io import atomic_write  # noqa: E402
from tsl_rl.report import log_figure_run  # noqa: E402
from tsl_rl.tables import episode_table, file_sha256, read_table, write_table  # noqa: E402


@dataclass
class Config:
    """Slope x speed robustness grid."""

    robot: str = "rabbit"
    checkpoint: Path = Path("results/rabbit_ppo/checkpoint_iter525.pt")
    speeds: tuple[float, ...] = (-1.0, -0.75, -0.5, -0.25, 0.0, 0.25, 0.5, 0.75, 1.0)  # v_x^d [m/s]
    speeds_y: tuple[float, ...] = (0.0,)  # v_y^d [m/s]; other values only for the 3D robot (digit)
    slopes: tuple[float, ...] = (-20.0, -15.0, -10.0, -5.0, 0.0, 5.0, 10.0, 15.0, 20.0)  # deg
    episodes: int = 3  # worlds (initial states) per cell
    seconds: float = 9.0
    settle_s: float = 1.5
    seed: int = 900_001
    out: Path = Path("results/fig_slope_grid")
    workers: int = 1  # processes over the grid's cells (one torch thread each); results do not depend on it
    wandb: bool = True
    wandb_online: bool = False
    replot: bool = False  # redraw from <out>/slope_grid_<robot>.csv (the committed episodes) without simulating
    compiled_qp: str = ""  # digit: the compiled TSID's QP solver ("proxqp", "eiquadprog"); "" = the default

    def __post_init__(self):
        if not self.speeds or not self.slopes or self.episodes < 1:
            raise ValueError(f"need at least one speed, one slope and one episode; got speeds {self.speeds}, "
                             f"slopes {self.slopes}, episodes {self.episodes}")
        if not self.speeds_y or (not robot_traits(self.robot).lateral and any(v != 0.0 for v in self.speeds_y)):
            raise ValueError(f"speeds_y must hold 0 only for the planar robot {self.robot!r} (lateral commands are "
                             f"for 3D robots); got {self.speeds_y}")
        if self.workers < 1:
            raise ValueError(f"workers must be >= 1, got {self.workers}")
        if not 0 <= self.settle_s < self.seconds:
            raise ValueError(f"settle_s must be in [0, seconds), got {self.settle_s} with seconds {self.seconds}")


def grid_cell(checkpoint: str, robot: str, episodes: int, seed: int, v: float, vy: float, alpha: float,
              seconds: float, settle_s: float, compiled_qp: str = "") -> list[dict]:
    """One cell: `episodes` worlds at constant command (v, vy) on slope alpha -> episode_table rows."""
    kw = {"speed_range_y": (vy, vy)} if robot_traits(robot).lateral else {}
    kw.update(compiled_qp_overrides(robot, compiled_qp))
    logs, env, _ = run_policy(Path(checkpoint), robot, episodes, seed, env_factory=EnvFactory,
                              speed_range=(v, v), speed_resample_prob=0.0, slope_range_deg=(alpha, alpha),
                              episode_steps=episode_steps_for(seconds, robot),
                              stop_when_all_fell=True, **kw)
    return episode_table(logs, env.dt_hl, int(round(settle_s / env.dt_hl)),
                         {"robot": robot, "v_x_d": v, "v_y_d": vy, "slope_deg": alpha}, checkpoint)


def main(cfg: Config) -> dict:
    ckpt_io.load(cfg.checkpoint)  # a missing or corrupt checkpoint fails here, before any worker starts
    cfg.out.mkdir(parents=True, exist_ok=True)
    lateral = robot_traits(cfg.robot).lateral
    stem = f"slope_grid_{cfg.robot}"
    common = {"checkpoint": str(cfg.checkpoint), "robot": cfg.robot, "episodes": cfg.episodes, "seed": cfg.seed,
              "seconds": cfg.seconds, "settle_s": cfg.settle_s}
    if cfg.compiled_qp:  # only when set, so that the caches of earlier grids still match
        common["compiled_qp"] = cfg.compiled_qp
    grid = [{**common, "v": v, "vy": vy, "alpha": a} for a in cfg.slopes for vy in cfg.speeds_y for v in cfg.speeds]
    cache = cfg.out / f".{stem}.progress.jsonl"  # finished cells; an interrupted grid resumes from it
    key = {**common, "checkpoint_sha256": file_sha256(cfg.checkpoint)}

    def report(i, cell, result):
        print(f"cell {i + 1}/{len(grid)} slope {cell['alpha']:+g} v_y {cell['vy']:+g} v_x {cell['v']:+g}: "
              + " ".join(f"{r['rmse_vx']:.2f}{'F' if r['fell'] else ''}" for r in result), flush=True)

    ck_name = cfg.checkpoint.name
    if cfg.replot:
        episodes = cfg.out / f"{stem}.csv"
        if not episodes.is_file():
            raise FileNotFoundError(f"--replot needs the grid's episodes in {episodes}; run the grid first")
        rows = read_table(episodes)
        in_csv = {(r["slope_deg"], r["v_x_d"], r.get("v_y_d", 0.0)) for r in rows}
        asked = {(c["alpha"], c["v"], c["vy"]) for c in grid}
        if in_csv != asked:
            raise ValueError(f"--replot: the grid in {cfg.out / f'{stem}.csv'} ({len(in_csv)} cells) is not the one "
                             f"asked for ({len(asked)} cells); pass its --slopes / --speeds / --speeds-y")
        ck_name = ", ".join(sorted({str(r["checkpoint"]) for r in rows}))
    else:
        rows = [r for res in run_cells(grid_cell, grid, cfg.workers, cache, key, report) for r in res]
        write_table(cfg.out / f"{stem}.csv", rows)
    shape = (len(cfg.speeds_y), len(cfg.slopes), len(cfg.speeds))
    rmse = {"vx": np.full(shape, np.nan), "vy": np.full(shape, np.nan)}
    falls = np.zeros(shape)
    cells = []
    for k, vy in enumerate(cfg.speeds_y):
        for i, a in enumerate(cfg.slopes):
            for j, v in enumerate(cfg.speeds):
                sel = [r for r in rows if r["slope_deg"] == a and r["v_x_d"] == v and r.get("v_y_d", 0.0) == vy]
                if not sel:
                    raise ValueError(f"no episode of cell slope {a:g} v_x {v:g} v_y {vy:g} in the grid's rows")
                for axis in ("vx", "vy"):
                    finite = [r[f"rmse_{axis}"] for r in sel if np.isfinite(r[f"rmse_{axis}"])]  # nan: fell settling
                    rmse[axis][k, i, j] = np.mean(finite) if finite else np.nan
                falls[k, i, j] = np.mean([r["fell"] for r in sel])
                alive = {axis: [r[f"rmse_{axis}"] for r in sel if not r["fell"] and np.isfinite(r[f"rmse_{axis}"])]
                         for axis in ("vx", "vy")}
                cells.append({"robot": cfg.robot, "slope_deg": a, "v_x_d": v, "v_y_d": vy, "episodes": len(sel),
                              "rmse_vx_mean": float(rmse["vx"][k, i, j]), "rmse_vy_mean": float(rmse["vy"][k, i, j]),
                              # over the episodes that did not fall (nan where all fell)
                              "rmse_vx_survivors": float(np.mean(alive["vx"])) if alive["vx"] else float("nan"),
                              "fall_fraction": float(falls[k, i, j]),
                              "rmse_vy_survivors": float(np.mean(alive["vy"])) if alive["vy"] else float("nan")})
    write_table(cfg.out / f"{stem}_cells.csv", cells)

    axes_shown = ("vx", "vy") if lateral else ("vx",)
    n = len(cfg.speeds_y)
    size = (8, 6) if n == 1 and not lateral else (4.2 * n + 1, 3.8 * len(axes_shown))
    fig, axs = plt.subplots(len(axes_shown), n, figsize=size, squeeze=False, layout="constrained")
    shown_vals = [r[(falls < 1.0) & np.isfinite(r)] for r in rmse.values()]  # the cells that get a colour
    vmax = max(0.5, max((float(v.max()) for v in shown_vals if v.size), default=0.0))
    for row, axis in enumerate(axes_shown):
        for k, vy in enumerate(cfg.speeds_y):
            ax, grid = axs[row, k], rmse[axis][k]
            all_fell = falls[k] >= 1.0  # no colour from pre-fall RMSE where every episode fell
            shown = np.ma.masked_where(all_fell | ~np.isfinite(grid), grid)
            ax.set_facecolor("0.75")
            im = ax.imshow(shown, origin="lower", cmap="viridis", vmin=0, vmax=vmax, aspect="auto")
            for i in range(len(cfg.slopes)):
                for j in range(len(cfg.speeds)):
                    if all_fell[i, j]:
                        ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, facecolor="0.75", edgecolor="0.4",
                                                   hatch="///", lw=0))
                        txt, color = "all\nfell", "k"
                    else:
                        txt = f"{grid[i, j]:.2f}" + (f"\n{falls[k, i, j]:.0%} fell" if falls[k, i, j] > 0 else "")
                        color = "w" if grid[i, j] < 0.45 * vmax else "k"
                    ax.text(j, i, txt, ha="center", va="center", fontsize=7 if n == 1 else 5.5, color=color)
            ax.set_xticks(range(len(cfg.speeds)), [f"{v:g}" for v in cfg.speeds], fontsize=7)
            ax.set_yticks(range(len(cfg.slopes)), [f"{a:g}" for a in cfg.slopes], fontsize=7)
            ax.set_xlabel(r"$v_x^d$ [m/s]")
            ax.set_ylabel(r"slope $\alpha$ [deg]")
            name = {"vx": "$v_x$", "vy": "$v_y$"}[axis]
            ax.set_title(f"RMSE of {name}" + (f", $v_y^d$ = {vy:g} m/s" if lateral else ""), fontsize=8)
    fig.colorbar(im, ax=axs.ravel().tolist(), label="speed RMSE [m/s] (before a fall)")
    fig.suptitle(f"{cfg.robot}: speed RMSE, {cfg.episodes} episodes per cell, {ck_name} "
                 f"(hatched grey: every episode fell)", fontsize=9)
    atomic_write(cfg.out / f"{stem}.png", lambda tmp: fig.savefig(tmp, dpi=120, format="png"))
    plt.close(fig)
    slopes = np.abs(np.asarray(cfg.slopes))
    surv = np.array([c["rmse_vx_survivors"] for c in cells])
    summary = {"robot": cfg.robot, "rmse_mean": float(np.nanmean(rmse["vx"])), "fall_fraction": float(falls.mean()),
               "rmse_survivors_mean": float(np.nanmean(surv)) if np.isfinite(surv).any() else float("nan"),
               "rmse_mean_within_10deg": float(np.nanmean(rmse["vx"][:, slopes <= 10]))}
    if lateral:
        summary["rmse_vy_mean"] = float(np.nanmean(rmse["vy"]))
    print(summary)
    cache.unlink(missing_ok=True)  # the outputs now hold every cell
    if cfg.wandb:
        log_figure_run(f"fig_slope_grid_{cfg.robot}", {k: str(v) for k, v in asdict(cfg).items()}, summary,
                       {stem: cfg.out / f"{stem}.png"}, {"cells": cfg.out / f"{stem}_cells.csv"},
                       online=cfg.wandb_online)
    return {"rows": rows, "cells": cells, "summary": summary}


if __name__ == "__main__":
    main(tyro.cli(Config, description=__doc__))
