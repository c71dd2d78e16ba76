"""ALIP planner + FL low level walking at a commanded speed (the walking-core check).

    python recipes/alip_walk.py --robot rabbit --speed 0.5
    python recipes/alip_walk.py --robot digit --speed 0.5 --speed-y 0.0 --worlds 1   # 3D ALIP + TSID

Prints a tracking summary and writes <out>/alip_walk_<robot>_<speed>.{csv,png}: commanded vs
actual average speed (v_avg over the last T, from the env) of each world.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import tyro

from envs import make_config, make_env, robot_traits
from tsl_rl.control.idqp import FLAT_FOOT_IDQP
from tsl_rl.io import atomic_write_text
from tsl_rl.metrics import speed_tracking
from tsl_rl.planners import alip_planner_for
from tsl_rl.plots import speed_plot
from tsl_rl.rollout import rollout


@dataclass
class Config:
    """ALIP walking run."""

    robot: str = "rabbit"  # registered env name: rabbit, rabbit_real, walker2d, digit
    speed: float = 0.5  # commanded speed [m/s], constant
    speed_y: float = 0.0  # lateral command [m/s] (3D robots: digit)
    slope_deg: float = 0.0  # ground slope [deg]
    worlds: int = 5  # worlds (initial states) simulated together
    steps: int = 300  # HL steps (300 = 9 s)
    seed: int = 0
    # envs/low_level.py; "" = the env's default: planar fast (C FL), reference (Python FL) or idqp;
    # digit compiled (C++ TSID) or python (Python TSID)
    low_level: str = ""
    idqp_flat_foot: bool = False  # idqp with tsl_rl.control.idqp.FLAT_FOOT_IDQP (flat-foot wrench, 1 cm CoP)
    integral_gain: float = 0.0  # ALIP planner speed-integral gain; 0 keeps ALIPPlannerConfig's
    out: Path = Path("results/alip_walk")


def main(cfg: Config) -> dict:
    common = dict(num_worlds=cfg.worlds, speed_range=(cfg.speed, cfg.speed), speed_resample_prob=0.0,
                  slope_range_deg=(cfg.slope_deg, cfg.slope_deg))
    lateral = robot_traits(cfg.robot).lateral
    ll = cfg.low_level or make_config(cfg.robot).low_level
    if lateral:
        env = make_env(cfg.robot, speed_range_y=(cfg.speed_y, cfg.speed_y), low_level=ll, **common)
        # "tsid" (compiled, the default) or "tsid_python" in file names and titles
        planner, low_level = alip_planner_for(env), "tsid" + ("" if ll == "compiled" else f"_{ll}")
    else:
        if cfg.speed_y != 0.0:
            raise ValueError(f"speed_y is for the 3D robot; {cfg.robot} is planar (got {cfg.speed_y})")
        if cfg.idqp_flat_foot:
            if ll != "idqp":
                raise ValueError(f"idqp_flat_foot needs low_level 'idqp', got {ll!r}")
            common["idqp"] = FLAT_FOOT_IDQP
        env = make_env(cfg.robot, low_level=ll, **common)
        gain = {"integral_gain": cfg.integral_gain} if cfg.integral_gain > 0 else {}
        planner, low_level = alip_planner_for(env, **gain), ll + ("_flatfoot" if cfg.idqp_flat_foot else "")
    logs = rollout(env, planner, cfg.steps, seed=cfg.seed)
    n = len(logs["done"])
    t = np.arange(1, n + 1) * env.dt_hl
    v = logs["info/v_avg"][:, :, 0]
    fell = logs["terminated"][-1, :, 0]
    summary = {"robot": cfg.robot, "speed": cfg.speed, "slope_deg": cfg.slope_deg, "hl_steps": n,
               "falls": int(fell.sum()), "touchdowns": logs["info/step_count"][-1, :, 0].tolist(),
               "max_slip_mm": float(1000 * logs["info/slip"][-1].max()) if "info/slip" in logs else float("nan"),
               "saturated_ticks": int(logs["info/saturated"].sum()),
               "non_foot_contact_ticks": int(logs["info/non_foot_contact"].sum()),
               "low_level": low_level, "ll_fallback_ticks": int(logs["info/ll_fallback"].sum()),
               "ll_ticks": int(logs["done"].size * env.cfg.episode.ticks_per_step)}
    if n * env.dt_hl > 5.0 + env.window * env.dt_hl:
        st = speed_tracking(logs, env.dt_hl, env.window, np.deg2rad(cfg.slope_deg), cfg.speed)
        summary["mean_abs_speed_err_last5s"] = st["mean_abs_err"].round(4).tolist()
        summary["mean_speed_last5s"] = st["mean_speed"].round(4).tolist()
    if lateral:
        v_y = logs["info/v_avg"][:, :, 1]
        summary["mean_lateral_speed_last5s"] = v_y[-int(round(5.0 / env.dt_hl)):].mean(0).round(4).tolist()
    for k, val in summary.items():
        print(f"{k:>26}: {val}")
    stem = f"alip_walk_{cfg.robot}_{cfg.speed:+.2f}" + ("" if low_level == "fast" else f"_{low_level}")
    if lateral:
        stem += f"_vy{cfg.speed_y:+.2f}"
    if cfg.slope_deg != 0.0:
        stem += f"_slope{cfg.slope_deg:+.1f}"
    header = "t_s,v_cmd," + ",".join(f"v_avg_{i}" for i in range(v.shape[1]))
    rows = [",".join(f"{x:.5f}" for x in (t[k], logs["observation"][k, 0, 6], *v[k])) for k in range(n)]
    atomic_write_text(cfg.out / f"{stem}.csv", header + "\n" + "\n".join(rows) + "\n")
    speed_plot(t, logs["observation"][:, 0, 6], v, cfg.out / f"{stem}.png",
               f"ALIP planner + {low_level} LL, {cfg.robot}, v_d = {cfg.speed} m/s, slope {cfg.slope_deg} deg")
    print(f"wrote {cfg.out / stem}.csv and .png")
    return summary


if __name__ == "__main__":
    main(tyro.cli(Config, description=__doc__))
