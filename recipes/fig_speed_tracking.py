"""Paper figure "Velocity tracking performance of the learned policy with different LL
controllers": one FL-trained policy per robot, evaluated without retraining under FL and ID-QP,
each with two gain sets, on speed profiles of envs/scenarios.py: SWEEP (0.5 m/s steps over
[-1, 1]) and AGGRESSIVE (jumps of 1 to 1.75 m/s).

    python recipes/fig_speed_tracking.py --checkpoints A.pt B.pt --robots rabbit walker2d
    python recipes/fig_speed_tracking.py --worlds 1 --seconds 1 --no-wandb ...   # smoke

Gain sets: "high" = the robot's FL gains (envs/robots/<robot>/constants.py), "low" = kp / 4 and
kd / 2 (same damping ratio, half the bandwidth). Labels: <R|W>-<FL|IDQP>-<high|low>. ID-QP is
tsl_rl.control.idqp.FLAT_FOOT_IDQP (flat feet: contact wrench with a 1 cm CoP bound; RABBIT's
point feet: its point-force ID-QP); --no-idqp-flat-foot runs the point-force formulation on both.
Writes per profile <out>/speed_tracking_<profile>.csv (time, command, world 0's v_avg per
condition) and .png, and speed_tracking_rmse.csv (per profile and condition: RMSE of the worst
world, settled RMSE, falls, fallbacks), and logs them to W&B.
"""

from dataclasses import asdict, dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import tyro  # noqa: E402

from envs import EnvFactory, episode_steps_for, make_config, scenarios  # noqa: E402
from tsl_rl.control.fl import FLConfig
from tsl_rl.control.idqp import FLAT_FOOT_IDQP  # noqa: E402
from tsl_rl.experiment import run_policy
from tsl_rl.io import atomic_write, atomic_write_text  # noqa: E402
from tsl_rl.metrics import commanded_speed, speed_rmse, until_fall  # noqa: E402
from tsl_rl.report import log_figure_run  # noqa: E402
from tsl_rl.tables import write_table  # noqa: E402

CONTROLLERS = {"FL": "fast", "IDQP": "idqp"}
GAIN_SCALE = {"high": (1.0, 1.0), "low": (0.25, 0.5)}  # (kp factor, kd factor)


@dataclass
class Config:
    """LL-agnosticism figure."""

    checkpoints: tuple[Path, ...] = (Path("results/rabbit_ppo/checkpoint_iter525.pt"),
                                     Path("results/walker2d_ppo/checkpoint_iter735.pt"))
    robots: tuple[str, ...] = ("rabbit", "walker2d")  # one per checkpoint
    worlds: int = 5
    seed: int = 900_001  # evaluation seed, never used in training
    seconds: float = 0.0  # 0: the whole profile (one 9 s episode)
    settle_steps: int = 25
    controllers: tuple[str, ...] = ("FL", "IDQP")
    gains: tuple[str, ...] = ("high", "low")
    out: Path = Path("results/fig_speed_tracking")
    wandb: bool = True
    wandb_online: bool = False
    profiles: tuple[str, ...] = ("SWEEP", "AGGRESSIVE")  # names in envs/scenarios.py
    # IDQP = tsl_rl.control.idqp.FLAT_FOOT_IDQP (flat feet: 1 cm CoP bound); False: the point-force
    # formulation (IDQPConfig defaults)
    idqp_flat_foot: bool = True

    def __post_init__(self):
        if len(self.checkpoints) != len(self.robots):
            raise ValueError(f"need one robot per checkpoint, got {len(self.checkpoints)} checkpoints and "
                             f"robots {self.robots}")
        for c in self.controllers:
            if c not in CONTROLLERS:
                raise ValueError(f"unknown controller {c!r}; expected one of {list(CONTROLLERS)}")
        for p in self.profiles:
            if not isinstance(getattr(scenarios, p, None), tuple):
                raise ValueError(f"unknown speed profile {p!r}; expected a name in envs/scenarios.py "
                                 f"(SWEEP, AGGRESSIVE)")
        for g in self.gains:
            if g not in GAIN_SCALE:
                raise ValueError(f"unknown gain set {g!r}; expected one of {list(GAIN_SCALE)}")


def gains(robot: str, name: str) -> FLConfig:
    """Gain set `name` of `robot`."""
    fl = make_config(robot).fl
    sp, sd = GAIN_SCALE[name]
    return FLConfig(kp=tuple(sp * k for k in fl.kp), kd=tuple(sd * k for k in fl.kd))


def evaluate(cfg: Config, profile_name: str):
    """Every (robot, controller, gains) on one profile: (table rows, time, {label: (v_cmd, v_avg)})."""
    table, curves, t = [], {}, None
    for ckpt, robot in zip(cfg.checkpoints, cfg.robots, strict=True):
        for ctrl in cfg.controllers:
            for gname in cfg.gains:
                label = f"{robot[0].upper()}-{ctrl}-{gname}"
                over = dict(speed_profile=getattr(scenarios, profile_name), low_level=CONTROLLERS[ctrl],
                            fl=gains(robot, gname))
                if ctrl == "IDQP" and cfg.idqp_flat_foot:
                    over["idqp"] = FLAT_FOOT_IDQP
                if cfg.seconds:
                    over["episode_steps"] = episode_steps_for(cfg.seconds, robot)
                logs, env, ck = run_policy(ckpt, robot, cfg.worlds, cfg.seed, env_factory=EnvFactory, **over)
                term = logs["terminated"][..., 0]
                rmse, settled = speed_rmse(logs), speed_rmse(logs, cfg.settle_steps)
                table.append({"profile": profile_name, "label": label, "robot": robot, "controller": ctrl,
                              "gains": gname, "checkpoint": str(ckpt), "samples": ck["frames"],
                              "falls": int(term.any(0).sum()), "worlds": cfg.worlds,
                              "rmse_mps": float(np.nanmax(rmse)), "rmse_settled_mps": float(np.nanmax(settled)),
                              "ll_fallback_ticks": int(logs["info/ll_fallback"].sum()),
                              "ticks": int(term.size * env.cfg.episode.ticks_per_step),
                              "saturated_ticks": int(logs["info/saturated"].sum())})
                t = np.arange(1, len(term) + 1) * env.dt_hl
                # the plotted world: the first that did not fall (world 0 if none did: then up to its fall)
                alive = np.flatnonzero(~term.any(0))
                w = int(alive[0]) if len(alive) else 0
                table[-1]["plotted_world"] = w
                curves[label] = (commanded_speed(logs)[:, 0], until_fall(logs["info/v_avg"][..., 0], term)[:, w])
                print(", ".join(f"{k}={v:.4f}" if isinstance(v, float) else f"{k}={v}" for k, v in table[-1].items()))
    return table, t, curves


def plot(cfg: Config, profile_name: str, table, t, curves, path: Path) -> None:
    """One panel per robot: the command and, per condition, the v_avg of its first world that did
    not fall (of world 0 up to its fall, marked x, where every world fell); every condition is in
    the legend with its falls."""
    v_cmd = next(iter(curves.values()))[0]
    fig, axes = plt.subplots(len(cfg.robots), 1, figsize=(9, 3.2 * len(cfg.robots)), sharex=True, squeeze=False)
    for ax, robot in zip(axes[:, 0], cfg.robots, strict=True):
        ax.plot(t, v_cmd, "k--", lw=1.5, label="commanded")
        for r in table:
            if r["robot"] == robot:
                ls = "-" if r["gains"] == "high" else ":"
                v = curves[r["label"]][1]
                w = r.get("plotted_world", 0)
                fell = f", all {r['worlds']} fell" if r["falls"] == r["worlds"] else ""
                (line,) = ax.plot(t, v, ls, lw=1.2,
                                  label=f"{r['label']}: {r['falls']}/{r['worlds']} fell; RMSE {r['rmse_mps']:.2f}, "
                                        f"settled {r['rmse_settled_mps']:.2f} (world {w}{fell})")
                last = np.flatnonzero(np.isfinite(v))
                if r["falls"] == r["worlds"] and len(last):  # the plotted world's fall
                    ax.plot(t[last[-1]], v[last[-1]], "x", color=line.get_color(), ms=9, mew=2)
        ax.set_ylabel(r"$\bar v_x$ [m/s]")
        ax.set_title(f"{robot}, {profile_name}: FL-trained policy under other LL controllers and gains "
                     f"(x: a fall)", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower left")
    axes[-1, 0].set_xlabel("time [s]")
    fig.tight_layout()
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=120, format="png"))
    plt.close(fig)


def main(cfg: Config) -> dict:
    cfg.out.mkdir(parents=True, exist_ok=True)
    table, images = [], {}
    for name in cfg.profiles:
        rows, t, curves = evaluate(cfg, name)
        table += rows
        labels = list(curves)
        v_cmd = curves[labels[0]][0]
        atomic_write_text(cfg.out / f"speed_tracking_{name}.csv", "t_s,v_cmd," + ",".join(labels) + "\n" + "".join(
            ",".join(f"{x:.5f}" for x in (t[k], v_cmd[k], *(curves[lb][1][k] for lb in labels))) + "\n"
            for k in range(len(t))))
        images[f"speed_tracking_{name}"] = cfg.out / f"speed_tracking_{name}.png"
        plot(cfg, name, rows, t, curves, images[f"speed_tracking_{name}"])
    write_table(cfg.out / "speed_tracking_rmse.csv", table)
    if cfg.wandb:
        log_figure_run("fig_speed_tracking", {k: str(v) for k, v in asdict(cfg).items()},
                       {f"{r['profile']}/{r['label']}/rmse_mps": r["rmse_mps"] for r in table}, images,
                       {"rmse": cfg.out / "speed_tracking_rmse.csv"}, online=cfg.wandb_online)
    return {"table": table}


if __name__ == "__main__":
    main(tyro.cli(Config, description=__doc__))
