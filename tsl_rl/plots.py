"""Matplotlib figures (Agg backend: no display needed)."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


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
    ax.set_title(title)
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
