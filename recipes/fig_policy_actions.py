"""Paper figure "Contribution of the policy actions for different speeds": the four HL actions
(swing-foot landing x, y, torso pitch, height offset) of a trained policy over time, at several
constant commanded speeds and through one steep speed change (actions whose bounds are empty,
like p_sw_y of the planar robots, are in the CSV but not plotted).

    python recipes/fig_policy_actions.py --checkpoint results/rabbit_ppo/checkpoint_iter525.pt --robot rabbit
    python recipes/fig_policy_actions.py ... --seconds 1 --no-wandb          # smoke

Deterministic policy, world 0 of `seed`, on flat ground unless --slope-deg (the paper's figure is
flat; with --slope-deg None world 0's slope is drawn from the seed in the checkpoint's training
env's slope range: Digit 0..10 deg, the planar recipes their env's default, flat).
A fallen world is not reset: its v_avg and actions after the fall step are NaN in the CSV and end
its line in the figure. Writes <out>/policy_actions_<robot>.csv (time, then per scenario: command,
v_avg and the four actions) and .png, and logs them to W&B.
"""

from dataclasses import asdict, dataclass, replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import tyro  # noqa: E402

from envs import (  # noqa: E402
    EnvFactory,
    episode_steps_for,
    robot_traits,
)
from tsl_rl import checkpoint as ckpt_io  # noqa: E402
from tsl_rl.experiment import run_policy
from tsl_rl.io import atomic_write, atomic_write_text  # noqa: E402
from tsl_rl.metrics import alive_mask, commanded_speed
from tsl_rl.report import log_figure_run  # noqa: E402

ACTIONS = ("p_sw_x [m]", "p_sw_y [m]", "torso pitch [rad]", "height offset [m]")


@dataclass
class Config:
    """Policy-actions figure."""

    checkpoint: Path = Path("results/rabbit_ppo/checkpoint_iter525.pt")
    robot: str = ""  # registered env; "" = the one the checkpoint was trained on (a mismatch is an error)
    speeds: tuple[float, ...] = (-1.0, -0.5, 0.0, 0.5, 1.0)  # constant commands [m/s]
    step_change: tuple[float, float, float] = (3.0, -0.5, 1.0)  # (t [s], v before, v after)
    seconds: float = 9.0
    seed: int = 900_001
    # deg, every scenario on this slope (0: flat, the paper's condition); None: the checkpoint's
    # training env's slope range, world 0's slope drawn from the seed (Digit: 0..10 deg; the planar
    # recipes: their env's default, flat); the slope is in the title
    slope_deg: float | None = 0.0
    out: Path = Path("results/fig_policy_actions")
    wandb: bool = True
    wandb_online: bool = False

    def __post_init__(self):
        if self.seconds <= 0:
            raise ValueError(f"seconds must be > 0, got {self.seconds}")
        if self.slope_deg is not None and not np.isfinite(self.slope_deg):
            raise ValueError(f"slope_deg must be a finite angle in degrees or None, got {self.slope_deg}")


def main(cfg: Config) -> dict:
    cfg = replace(cfg, robot=ckpt_io.resolve_env(cfg.checkpoint, cfg.robot))
    cfg.out.mkdir(parents=True, exist_ok=True)
    t0, v0, v1 = cfg.step_change
    scenarios = {f"v_d = {v:+.1f}": ((0.0, v),) for v in cfg.speeds}
    scenarios[f"step {v0:+.1f} -> {v1:+.1f} at {t0} s"] = ((0.0, v0), (t0, v1))
    slope = {} if cfg.slope_deg is None else {"slope_range_deg": (cfg.slope_deg, cfg.slope_deg)}
    res, t = {}, None
    for name, profile in scenarios.items():
        logs, env, ck = run_policy(cfg.checkpoint, cfg.robot, 1, cfg.seed, env_factory=EnvFactory,
                                   speed_profile=profile, episode_steps=episode_steps_for(cfg.seconds, cfg.robot),
                                   **slope)
        term = np.asarray(logs["terminated"][:, 0, 0], dtype=bool)
        fell = bool(term.any())
        # the world lies where it fell from the step after its fall: not walking data
        walking = alive_mask(term)
        v_avg = np.where(walking, logs["info/v_avg"][:, 0, 0], np.nan)
        a = np.where(walking[:, None], logs["action"][:, 0], np.nan)
        t = np.arange(1, len(logs["done"]) + 1) * env.dt_hl
        res[name] = {"v_cmd": commanded_speed(logs)[:, 0], "v_avg": v_avg, "actions": a, "fell": fell,
                     "t_fall_s": float(t[int(np.argmax(term))]) if fell else float("nan"),
                     "slope_deg": float(np.rad2deg(np.asarray(env.alpha).reshape(-1)[0]))}
        half = a[len(a) // 2:][walking[len(a) // 2:]]
        print(f"{name}: fell={fell}" + (f" at {res[name]['t_fall_s']:.2f} s" if fell else "")
              + f", mean actions (last half, before a fall) {np.round(half.mean(0), 3).tolist() if len(half) else '-'}")
    names = list(res)
    header = ["t_s"] + [f"{n}/{c}" for n in names for c in ("v_cmd", "v_avg", "p_sw_x", "p_sw_y", "pitch", "dh")]
    rows = [[t[k]] + [x for n in names for x in (res[n]["v_cmd"][k], res[n]["v_avg"][k], *res[n]["actions"][k])]
            for k in range(len(t))]
    stem = f"policy_actions_{cfg.robot}"
    atomic_write_text(cfg.out / f"{stem}.csv", ",".join(header) + "\n" + "".join(
        ",".join(f"{x:.5f}" for x in r) + "\n" for r in rows))

    used = [i for i in range(4) if env.cfg.action_low[i] < env.cfg.action_high[i]]  # planar: no p_sw_y
    fig, axes = plt.subplots(1 + len(used), 1, figsize=(9, 2.3 * (1 + len(used))), sharex=True)
    for j, n in enumerate(names):
        style = dict(color=f"C{j}", lw=1.2, ls="-" if n.startswith("v_d") else "--")
        label = n + (f" (fell at {res[n]['t_fall_s']:.1f} s)" if res[n]["fell"] else "")
        axes[0].plot(t, res[n]["v_avg"], label=label, **style)
        axes[0].plot(t, res[n]["v_cmd"], color=f"C{j}", lw=0.6, ls=":")
        for row, i in enumerate(used):
            axes[row + 1].plot(t, res[n]["actions"][:, i], **style)
    axes[0].set_ylabel("v_avg [m/s]\n(dotted: command)")
    for row, i in enumerate(used):
        # a 3D robot's actions are in the frame of a left stance (right stances mirrored): p_sw_y < 0 is
        # the swing foot's side of the stance foot at every step
        axes[row + 1].set_ylabel(ACTIONS[i] + ("\n(left-stance frame)" if i == 1 and robot_traits(cfg.robot).lateral
                                               else ""))
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=3)
    axes[-1].set_xlabel("time [s]")
    where = ", ".join(f"{x:g}" for x in sorted({round(r["slope_deg"], 2) for r in res.values()}))
    axes[0].set_title(f"{cfg.robot}: HL policy actions ({cfg.checkpoint.name}, {ck['frames']:,} samples), "
                      f"slope {where} deg", fontsize=10)
    fig.tight_layout()
    atomic_write(cfg.out / f"{stem}.png", lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    plt.close(fig)
    if cfg.wandb:
        log_figure_run(f"fig_policy_actions_{cfg.robot}", {k: str(v) for k, v in asdict(cfg).items()},
                       {f"{n}/fell": float(r["fell"]) for n, r in res.items()},
                       {stem: cfg.out / f"{stem}.png"}, {}, online=cfg.wandb_online)
    return res


if __name__ == "__main__":
    main(tyro.cli(Config, description=__doc__))
