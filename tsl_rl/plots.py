"""Matplotlib figures (Agg backend: no display needed)."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def speed_plot(t, v_cmd, v_actual, path, title: str) -> None:
    """Commanded vs actual average speed over time, one line per world; saved to `path`."""
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(t, v_cmd, "k--", lw=1.5, label="commanded")
    for i in range(v_actual.shape[1]):
        ax.plot(t, v_actual[:, i], lw=1, alpha=0.8, label=f"world {i}" if v_actual.shape[1] > 1 else "actual")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("v_avg [m/s]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def tracking_and_actions_plot(t, v_cmd, v_actual, actions, action_names, path, title: str) -> None:
    """Speed tracking (top) and the HL actions of world 0 over time (bottom)."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ax = axes[0]
    ax.plot(t, v_cmd, "k--", lw=1.5, label="commanded")
    for i in range(v_actual.shape[1]):
        ax.plot(t, v_actual[:, i], lw=1, alpha=0.8, label=f"world {i}")
    ax.set_ylabel("v_avg [m/s]")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=3)
    ax = axes[1]
    for j, name in enumerate(action_names):
        ax.plot(t, actions[:, j], lw=1, label=name)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("action (world 0)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=4)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def continuous_wall(metrics: dict) -> np.ndarray:
    """Wall time [s] per iteration; where a resumed process restarted its clock, continue it."""
    wall = np.asarray(metrics["wall_s"], dtype=float).copy()
    step = metrics["time_collect_s"] + metrics["time_learn_s"]
    for i in range(1, len(wall)):
        if wall[i] < wall[i - 1]:
            wall[i:] += wall[i - 1] + step[i] - wall[i]
    return wall


def training_curves(metrics: dict, evals: dict, path, title: str) -> None:
    """Return and speed error vs samples (top) and vs wall time (bottom).

    metrics/evals: column name -> numpy array (from metrics.csv / eval.csv).
    """
    fig, axes = plt.subplots(2, 2, figsize=(10, 6))
    wall = continuous_wall(metrics)
    for row, x, xlabel in ((0, metrics["frames"] / 1e6, "samples [millions]"), (1, wall / 60.0, "wall time [min]")):
        ax = axes[row, 0]
        ax.plot(x, metrics["episode_return"], lw=1, label="train episode return")
        if "return" in evals and len(evals["return"]):
            xe = np.interp(evals["frames"], metrics["frames"], x)
            ax.plot(xe, evals["return"], "o-", ms=3, label="eval return (deterministic)")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("return")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        ax = axes[row, 1]
        ax.plot(x, metrics["speed_abs_err"], lw=1, label="train mean |e_vx|")
        if "speed_rmse" in evals and len(evals["speed_rmse"]):
            xe = np.interp(evals["frames"], metrics["frames"], x)
            ax.plot(xe, evals["speed_rmse"], "o-", ms=3, label="eval speed RMSE (SWEEP)")
            if "speed_rmse_settled" in evals:
                ax.plot(xe, evals["speed_rmse_settled"], "s-", ms=3, label="eval settled RMSE")
        ax.axhline(0.15, color="k", ls=":", lw=1, label="0.15 m/s")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("speed error [m/s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
