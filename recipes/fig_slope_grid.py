"""Paper figure "Robustness ... terrain slope and target speed" for the planar robots: RMSE of
v_avg_x against v_x^d over a grid of commanded speeds x ground slopes, several episodes per cell.

    python recipes/fig_slope_grid.py --robot rabbit --checkpoint results/rabbit_ppo/checkpoint_iter525.pt
    python recipes/fig_slope_grid.py ... --speeds 0.5 --slopes 0 5 --episodes 1 --seconds 1 --no-wandb  # smoke

Each cell is one batched env with `episodes` worlds (initial states from `seed`), constant command
and slope, deterministic policy, FL low level. RMSE is over each episode's steps before its fall,
without the first `settle_s` (start-up from standing); a cell's RMSE is the mean over its episodes
that lived past settle_s (blank where none did). Policies trained on flat ground only
(slope_max_deg = 0) meet every non-zero slope outside their training distribution.
Writes <out>/slope_grid_<robot>.csv (one row per episode: tsl_rl.evaluate.episode_table),
slope_grid_<robot>_cells.csv and slope_grid_<robot>.png (RMSE heatmap, falls marked), and logs
them to W&B.
"""

import sys
from dataclasses import asdict, dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import tyro  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from evaluate_policy import run_policy  # noqa: E402

from envs import episode_steps_for  # noqa: E402
from tsl_rl.evaluate import episode_table, write_table  # noqa: E402
from tsl_rl.io import atomic_write  # noqa: E402
from tsl_rl.report import log_figure_run  # noqa: E402


@dataclass
class Config:
    """Slope x speed robustness grid."""

    robot: str = "rabbit"
    checkpoint: Path = Path("results/rabbit_ppo/checkpoint_iter525.pt")
    speeds: tuple[float, ...] = (-1.0, -0.75, -0.5, -0.25, 0.0, 0.25, 0.5, 0.75, 1.0)  # v_x^d [m/s]
    slopes: tuple[float, ...] = (-20.0, -15.0, -10.0, -5.0, 0.0, 5.0, 10.0, 15.0, 20.0)  # deg
    episodes: int = 3  # worlds (initial states) per cell
    seconds: float = 9.0
    settle_s: float = 1.5
    seed: int = 900_001
    out: Path = Path("results/fig_slope_grid")
    wandb: bool = True
    wandb_online: bool = False

    def __post_init__(self):
        if not self.speeds or not self.slopes or self.episodes < 1:
            raise ValueError(f"need at least one speed, one slope and one episode; got speeds {self.speeds}, "
                             f"slopes {self.slopes}, episodes {self.episodes}")
        if not 0 <= self.settle_s < self.seconds:
            raise ValueError(f"settle_s must be in [0, seconds), got {self.settle_s} with seconds {self.seconds}")


def main(cfg: Config) -> dict:
    cfg.out.mkdir(parents=True, exist_ok=True)
    rows = []
    steps = episode_steps_for(cfg.seconds, cfg.robot)
    for alpha in cfg.slopes:
        for v in cfg.speeds:
            logs, env, _ = run_policy(cfg.checkpoint, cfg.robot, cfg.episodes, cfg.seed, speed_range=(v, v),
                                      speed_resample_prob=0.0, slope_range_deg=(alpha, alpha), episode_steps=steps)
            rows += episode_table(logs, env.dt_hl, int(round(cfg.settle_s / env.dt_hl)),
                                  {"robot": cfg.robot, "v_x_d": v, "slope_deg": alpha}, cfg.checkpoint)
        print(f"slope {alpha:+.0f} deg: " + " ".join(
            f"{r['rmse_vx']:.2f}{'F' if r['fell'] else ''}" for r in rows if r["slope_deg"] == alpha))
    stem = f"slope_grid_{cfg.robot}"
    write_table(cfg.out / f"{stem}.csv", rows)
    rmse = np.full((len(cfg.slopes), len(cfg.speeds)), np.nan)
    falls = np.zeros_like(rmse)
    cells = []
    for i, a in enumerate(cfg.slopes):
        for j, v in enumerate(cfg.speeds):
            sel = [r for r in rows if r["slope_deg"] == a and r["v_x_d"] == v]
            finite = [r["rmse_vx"] for r in sel if np.isfinite(r["rmse_vx"])]  # nan: fell while settling
            rmse[i, j] = np.mean(finite) if finite else np.nan
            falls[i, j] = np.mean([r["fell"] for r in sel])
            cells.append({"robot": cfg.robot, "slope_deg": a, "v_x_d": v, "episodes": len(sel),
                          "rmse_vx_mean": float(rmse[i, j]), "fall_fraction": float(falls[i, j])})
    write_table(cfg.out / f"{stem}_cells.csv", cells)

    fig, ax = plt.subplots(figsize=(8, 6))
    im = ax.imshow(rmse, origin="lower", cmap="viridis", vmin=0, vmax=max(0.5, float(np.nanmax(rmse))), aspect="auto")
    for i in range(len(cfg.slopes)):
        for j in range(len(cfg.speeds)):
            txt = f"{rmse[i, j]:.2f}" + (f"\n{falls[i, j]:.0%} fell" if falls[i, j] > 0 else "")
            ax.text(j, i, txt, ha="center", va="center", fontsize=6, color="w" if rmse[i, j] < 0.3 else "k")
    ax.set_xticks(range(len(cfg.speeds)), [f"{v:g}" for v in cfg.speeds])
    ax.set_yticks(range(len(cfg.slopes)), [f"{a:g}" for a in cfg.slopes])
    ax.set_xlabel("v_x^d [m/s]")
    ax.set_ylabel("slope [deg] (policy trained on 0 deg)")
    ax.set_title(f"{cfg.robot}: speed RMSE [m/s], {cfg.episodes} episodes per cell, {cfg.checkpoint.name}", fontsize=9)
    fig.colorbar(im, ax=ax, label="RMSE v_x [m/s]")
    fig.tight_layout()
    atomic_write(cfg.out / f"{stem}.png", lambda tmp: fig.savefig(tmp, dpi=120, format="png"))
    plt.close(fig)
    summary = {"robot": cfg.robot, "rmse_mean": float(np.nanmean(rmse)), "fall_fraction": float(falls.mean()),
               "rmse_mean_within_10deg": float(np.nanmean(rmse[np.abs(np.asarray(cfg.slopes)) <= 10]))}
    print(summary)
    if cfg.wandb:
        log_figure_run(f"fig_slope_grid_{cfg.robot}", {k: str(v) for k, v in asdict(cfg).items()}, summary,
                       {stem: cfg.out / f"{stem}.png"}, {"cells": cfg.out / f"{stem}_cells.csv"},
                       online=cfg.wandb_online)
    return {"rows": rows, "cells": cells, "summary": summary}


if __name__ == "__main__":
    main(tyro.cli(Config))
