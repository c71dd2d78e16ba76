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
