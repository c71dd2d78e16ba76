"""Paper figure "Comparison of HL-RL with ALIP-based controller": speed tracking (top) and the
centroidal angular momentum L_CoM (bottom) of the trained HL policy and of the ALIP planner
(tsl_rl/planners.py) over the same speed profile, initial states and low level (FL; Digit: TSID
and the 3D planner, with L_CoM the norm of its 3 components), per robot.

    python recipes/fig_alip_comparison.py
    python recipes/fig_alip_comparison.py --robots rabbit --checkpoints A.pt --seconds 1 --no-wandb  # smoke
    python recipes/fig_alip_comparison.py --robots digit --checkpoints <digit ckpt>

Writes <out>/alip_comparison.csv (time, command, world 0's v_avg and L_CoM per robot and
controller), alip_comparison_table.csv (per robot and controller: RMSE of the worst world, settled
RMSE, falls, mean |L_CoM| at |v_d| <= 0.5 and at |v_d| = 1) and alip_comparison.png, and logs them
to W&B.
"""

from dataclasses import asdict, dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import tyro  # noqa: E402

from envs import EnvFactory, episode_steps_for, make_env, robot_traits, scenarios  # noqa: E402
from tsl_rl.experiment import run_policy, training_env_overrides
from tsl_rl.io import atomic_write, atomic_write_text  # noqa: E402
from tsl_rl.metrics import alive_mask, commanded_speed, speed_rmse, until_fall  # noqa: E402
from tsl_rl.planners import alip_planner_for  # noqa: E402
from tsl_rl.report import log_figure_run  # noqa: E402
from tsl_rl.rollout import rollout  # noqa: E402
from tsl_rl.tables import write_table  # noqa: E402


@dataclass
class Config:
    """HL policy vs ALIP planner."""

    robots: tuple[str, ...] = ("rabbit", "walker2d")
    checkpoints: tuple[Path, ...] = (Path("results/rabbit_ppo/checkpoint_iter525.pt"),
                                     Path("results/walker2d_ppo/checkpoint_iter735.pt"))
    profile: str = "SWEEP"  # a name in envs/scenarios.py
    worlds: int = 5
    seed: int = 900_001
    seconds: float = 0.0  # 0: one whole episode (9 s)
    settle_steps: int = 25
    out: Path = Path("results/fig_alip_comparison")
    wandb: bool = True
    wandb_online: bool = False

    def __post_init__(self):
        if len(self.robots) != len(self.checkpoints):
            raise ValueError(f"need one checkpoint per robot, got robots {self.robots} and "
                             f"{len(self.checkpoints)} checkpoints")
        if not isinstance(getattr(scenarios, self.profile, None), tuple):
            raise ValueError(f"unknown speed profile {self.profile!r}; expected a name in envs/scenarios.py")


def summarize(robot: str, controller: str, logs: dict, settle_steps: int) -> dict:
    """One table row from a rollout (worlds before their first fall)."""
    term = logs["terminated"][..., 0]
    alive = alive_mask(term)
    v_d = commanded_speed(logs)
    L = np.abs(_L_com(logs))
    slow, fast = alive & (np.abs(v_d) <= 0.5), alive & (np.abs(v_d) >= 0.99)
    return {"robot": robot, "controller": controller, "falls": int(term.any(0).sum()), "worlds": term.shape[1],
            "rmse_mps": float(np.nanmax(speed_rmse(logs))),
            "rmse_settled_mps": float(np.nanmax(speed_rmse(logs, settle_steps))),
            "L_com_abs_mean_slow": float(L[slow].mean()) if slow.any() else np.nan,
            "L_com_abs_mean_fast": float(L[fast].mean()) if fast.any() else np.nan}


def _L_com(logs) -> np.ndarray:
    """Centroidal angular momentum per step and world [kg m^2/s]: the planar robots' L_y (signed),
    the 3D robot's |L| (norm of its 3 components)."""
    L = logs["info/L_com"]
    return L[..., 0] if L.shape[-1] == 1 else np.linalg.norm(L, axis=-1)


def main(cfg: Config) -> dict:
    cfg.out.mkdir(parents=True, exist_ok=True)
    profile = getattr(scenarios, cfg.profile)
    over = {"speed_profile": profile}
    table, series, t = [], {}, None
    for robot, ckpt in zip(cfg.robots, cfg.checkpoints, strict=True):
        if cfg.seconds:
            over["episode_steps"] = episode_steps_for(cfg.seconds, robot)
        pol_logs, env, ck = run_policy(ckpt, robot, cfg.worlds, cfg.seed, env_factory=EnvFactory, **over)
        # the baseline walks on the policy's gait (its height reference on slopes, GaitConfig) and
        # low level (its TSID weights, e.g. paper4's w_height)
        trained = training_env_overrides(ckpt, ck)
        same = {k: trained[k] for k in ("gait", "tsid") if trained.get(k)}
        alip_env = make_env(robot, num_worlds=cfg.worlds, **same, **over)
        alip_logs = rollout(alip_env, alip_planner_for(alip_env), alip_env.cfg.episode.episode_steps, seed=cfg.seed,
                            stop_on_done=False)
        t = np.arange(1, len(pol_logs["done"]) + 1) * env.dt_hl
        for name, logs in (("HL-RL", pol_logs), ("ALIP", alip_logs)):
            table.append(summarize(robot, name, logs, cfg.settle_steps))
            term = logs["terminated"][..., 0]  # plots and CSV stop at world 0's fall
            series[(robot, name)] = (commanded_speed(logs)[:, 0], until_fall(logs["info/v_avg"][..., 0], term)[:, 0],
                                     until_fall(_L_com(logs), term)[:, 0], bool(term[:, 0].any()))
            print(", ".join(f"{k}={v:.4f}" if isinstance(v, float) else f"{k}={v}" for k, v in table[-1].items()))

    keys = list(series)
    v_cmd = series[keys[0]][0]
    # L_com: signed L_y for the planar robots, |L| for Digit (_L_com)
    header = ["t_s", "v_cmd"] + [f"{r}/{c}/{q}" for r, c in keys
                                 for q in ("v_avg", "L_com_norm" if robot_traits(r).lateral else "L_com_y")]
    atomic_write_text(cfg.out / "alip_comparison.csv", ",".join(header) + "\n" + "".join(
        ",".join(f"{x:.5f}" for x in (t[k], v_cmd[k], *(y for key in keys for y in (series[key][1][k],
                                                                                      series[key][2][k]))))
        + "\n" for k in range(len(t))))
    write_table(cfg.out / "alip_comparison_table.csv", table)

    fig, axes = plt.subplots(2, len(cfg.robots), figsize=(6.5 * len(cfg.robots), 6), sharex=True, squeeze=False)
    for j, robot in enumerate(cfg.robots):
        top, bottom = axes[0, j], axes[1, j]
        top.plot(t, v_cmd, "k--", lw=1.5, label="commanded")
        for name, color in (("HL-RL", "C0"), ("ALIP", "C3")):
            _, v, L, fell = series[(robot, name)]
            row = next(r for r in table if r["robot"] == robot and r["controller"] == name)
            before = " before the falls" if row["falls"] else ""  # speed_rmse stops at each world's fall
            top.plot(t, v, color=color, lw=1.2, label=f"{name} (settled RMSE {row['rmse_settled_mps']:.3f}{before}, "
                                                       f"falls {row['falls']}/{row['worlds']})")
            bottom.plot(t, L, color=color, lw=1.0, label=name + (" (fell)" if fell else ""))
        top.set_title(f"{robot}: {cfg.profile}, world 0", fontsize=9)
        top.set_ylabel(r"$\bar v_x$ [m/s]")
        # the planar robots' signed L_y; Digit's norm of its 3 components (_L_com)
        bottom.set_ylabel(r"$\|L_\mathrm{CoM}\|$ [kg m$^2$/s]" if robot_traits(robot).lateral
                          else r"$L^y_\mathrm{CoM}$, signed [kg m$^2$/s]")
        bottom.set_xlabel("time [s]")
        for ax in (top, bottom):
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
    fig.tight_layout()
    atomic_write(cfg.out / "alip_comparison.png", lambda tmp: fig.savefig(tmp, dpi=120, format="png"))
    plt.close(fig)
    if cfg.wandb:
        log_figure_run("fig_alip_comparison", {k: str(v) for k, v in asdict(cfg).items()},
                       {f"{r['robot']}/{r['controller']}/rmse_settled_mps": r["rmse_settled_mps"] for r in table},
                       {"alip_comparison": cfg.out / "alip_comparison.png"},
                       {"table": cfg.out / "alip_comparison_table.csv"}, online=cfg.wandb_online)
    return {"table": table}


if __name__ == "__main__":
    main(tyro.cli(Config, description=__doc__))
