"""TaskSpaceEnv HL steps/s with the FL low level vs physics alone replaying the same trajectory.

    python bench/bench_task_space.py [--robots rabbit walker2d digit] [--worlds 16] [--steps 150]

Digit (envs/spatial_env.py, 3D ALIP planner at 0.5 m/s) has three low levels: "tsid" (Python gait,
pinocchio + piqp TSID, the reference), "tsid_compiled" (the HL step's ticks in C++: pinocchio
C++ + ProxQP, tsl_rl/control/fast_tsid.py) and "tsid_compiled_eiquadprog" (the same with
eiquadprog's active-set QP solver, TSIDConfig.compiled_qp). The reference records its torques for
the replay; the compiled ones run the same episode (tests/test_fast_tsid.py: same rollout) against
that replay.
Both rows give the TSID call alone in us per tick (the compiled one timed inside C++).

The env runs the ALIP planner (planner time included). The reference (Python) low level runs
once with every world's torques recorded per tick; physics alone then replays those torques
from the same initial states with mj_step (same contacts: the final-state drift column checks
it), with no controller, gait, planner or TorchRL. The fast (C) low level runs the same episode
(tests/test_fast_ll.py: same rollout to 1e-5). ratio = env HL steps/s / replay HL steps/s
(goal >= 0.7 for the fast path). The ID-QP low level (Python gait + piqp) records and replays its
own torques. "non-physics us/tick" = (env time - replay time) / LL ticks: gait, controller,
planner and TorchRL per 1 ms tick; "controller alone us/tick" times every per-tick (Python)
controller call (planar rows from d947e47 on: their env HL steps/s then include the timer's two
perf_counter calls per tick) and the compiled TSID's solves inside C++. The reference row of a
robot's core is always run and reported. ROWS
lists each core's rows (one table for the planar and the 3D robots, chosen by the robot's
registered traits). Appends rows to bench/results_task_space.md.
"""

import argparse
import math
import platform
import subprocess
import time
from pathlib import Path

import mujoco
import numpy as np
import torch
import torchrl

from envs import make_env, robot_traits
from envs.low_level import PLANAR, SPATIAL, low_level
from tsl_rl.planners import alip_planner_for

# bench rows per core (envs.low_level's dims): row name -> env overrides. The first row is the
# reference: a per-tick Python low level whose torques are recorded and replayed (physics alone);
# a row of the same formulation (LowLevelSpec.controller) runs the same episode and is compared
# with that replay; another formulation (ID-QP) records and replays its own torques
ROWS = {
    PLANAR: {"reference": {"low_level": "reference"}, "fast": {"low_level": "fast"}, "idqp": {"low_level": "idqp"}},
    SPATIAL: {"tsid": {"low_level": "python"},
              "tsid_compiled": {"low_level": "compiled", "tsid": {"compiled_qp": "proxqp"}},
              "tsid_compiled_eiquadprog": {"low_level": "compiled", "tsid": {"compiled_qp": "eiquadprog"}}},
}
# --low-levels names of the planar rows that also select the 3D rows (the compiled TSIDs ride on "fast")
SPATIAL_SELECT = {"tsid_compiled": ("tsid_compiled", "fast"), "tsid_compiled_eiquadprog": ("tsid_compiled_eiquadprog",
                                                                                          "fast")}


def dims_of(robot: str) -> int:
    return SPATIAL if robot_traits(robot).lateral else PLANAR


def run_env(robot: str, worlds: int, steps: int, row: str, record: bool = False):
    overrides = ROWS[dims_of(robot)][row]
    env = make_env(robot, num_worlds=worlds, speed_profile=((0.0, 0.5),), slope_range_deg=(0.0, 0.0), **overrides)
    spec = low_level(overrides["low_level"])
    env.set_seed(0)
    td = env.reset()
    init = [(w.d.qpos.copy(), w.d.qvel.copy(), w.d.mocap_quat.copy()) for w in env.worlds]
    ctrls = [[] for _ in env.worlds]
    if record:
        for i, w in enumerate(env.worlds):
            orig = w.step  # one world API (WorldBase.step) for the planar and the 3D worlds

            def rec(u, _orig=orig, _log=ctrls[i]):
                _log.append(np.array(u))
                _orig(u)

            w.step = rec
    env.controller_time = 0.0
    if not spec.compiled:  # time the per-tick controller calls alone
        ctl = env.controller

        class _Timed:
            def __getattr__(self, name):
                return getattr(ctl, name)

            def control(self, *args):  # the low-level interface (tsl_rl/control/interface.py)
                t = time.perf_counter()
                out = ctl.control(*args)
                env.controller_time += time.perf_counter() - t
                return out

        env.controller = _Timed()
    planner = alip_planner_for(env)  # the planar or the 3D ALIP planner, from env.alip_parameters()
    t0 = time.perf_counter()
    with torch.no_grad():
        for _ in range(steps):
            td = env.step(planner(td))["next"]
    elapsed = time.perf_counter() - t0
    # a compiled loop's own solve timer where it keeps one (the compiled TSID), else unmeasured
    env.controller_time = getattr(env.controller, "solve_seconds", math.nan) if spec.compiled else env.controller_time
    return env, init, ctrls, elapsed


def replay(m, init, ctrls) -> tuple[float, list]:
    """Physics alone: mj_step with recorded torques from the recorded initial states."""
    datas = []
    for q, v, mq in init:
        d = mujoco.MjData(m)
        d.qpos[:], d.qvel[:], d.mocap_quat[:] = q, v, mq
        mujoco.mj_forward(m, d)
        datas.append(d)
    t0 = time.perf_counter()
    for d, log in zip(datas, ctrls, strict=True):
        for u in log:
            d.ctrl[:] = u
            mujoco.mj_step(m, d)
    return time.perf_counter() - t0, datas


def bench(robot: str, worlds: int, steps: int, low_levels) -> list[dict]:
    """Rows of the robot's core (ROWS) selected by `low_levels` (the reference row always runs)."""
    rows_of = ROWS[dims_of(robot)]
    ref, *others = rows_of
    names = [ref] + [r for r in others if any(s in low_levels for s in SPATIAL_SELECT.get(r, (r,)))]
    ref_spec = low_level(rows_of[ref]["low_level"])
    runs = {}
    for name in names:
        spec = low_level(rows_of[name]["low_level"])
        own = name == ref or spec.controller != ref_spec.controller  # records and replays its own torques
        env, init, ctrls, t_env = run_env(robot, worlds, steps, name, record=own)
        if own:
            t_ph, datas = replay(env.model, init, ctrls)
        else:
            t_ph, datas = runs[ref][2], runs[ref][3]
        runs[name] = (env, t_env, t_ph, datas)
    rows = []
    for name, (e, t_env, t_ph, ds) in runs.items():
        n = worlds * steps
        ticks = n * e.cfg.episode.ticks_per_step
        drift = max(np.abs(d.qpos - w.d.qpos).max() for d, w in zip(ds, e.worlds, strict=True))
        rows.append({"robot": robot, "low_level": name, "worlds": worlds, "env_hl_per_s": n / t_env,
                     "physics_hl_per_s": n / t_ph, "ratio": t_ph / t_env, "replay_drift_m": drift,
                     "ll_us_per_tick": 1e6 * (t_env - t_ph) / ticks,
                     "controller_us_per_tick": 1e6 * e.controller_time / ticks})
    return rows


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--robots", nargs="+", default=["rabbit", "walker2d"])
    p.add_argument("--worlds", type=int, default=16)
    p.add_argument("--steps", type=int, default=150)
    p.add_argument("--low-levels", nargs="+", default=["reference", "fast", "idqp"],
                   choices=sorted({*ROWS[PLANAR], *ROWS[SPATIAL]}))
    a = p.parse_args()
    torch.set_num_threads(1)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    rows = [row for r in a.robots for row in bench(r, a.worlds, a.steps, a.low_levels)]
    head = ("| date | commit | machine | mujoco | torchrl | robot | low level | worlds | env HL steps/s "
            "| physics HL steps/s | ratio | replay drift m | non-physics us/tick | controller alone us/tick |")
    lines = []
    for r in rows:
        lines.append(f"| {time.strftime('%Y-%m-%d')} | {commit} | {platform.processor() or platform.machine()} "
                     f"{torch.get_num_threads()}thr | {mujoco.__version__} | {torchrl.__version__} | {r['robot']} | "
                     f"{r['low_level']} | "
                     f"{r['worlds']} | {r['env_hl_per_s']:.0f} | {r['physics_hl_per_s']:.0f} | {r['ratio']:.3f} | "
                     f"{r['replay_drift_m']:.1e} | {r['ll_us_per_tick']:.1f} | "
                     f"{r.get('controller_us_per_tick', float('nan')):.1f} |")
    print(head)
    print("\n".join(lines))
    out = Path(__file__).parent / "results_task_space.md"
    if not out.exists() or head not in out.read_text():
        with out.open("a") as f:
            f.write("\n" + head + "\n|" + "---|" * 14 + "\n")
    with out.open("a") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
