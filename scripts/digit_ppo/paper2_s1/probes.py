"""Probes of ALIP planner + TSID walking Digit on a slope (results/digit_ppo/README.md, the
lateral-asymmetry and limp notes). Each runs worlds from seed 0 at v_x = 0.5 m/s; "switch"
schedules walk (0.5, 0) m/s for 3 s, then (0.5, v_y):

    OMP_NUM_THREADS=1 python scripts/digit_ppo/paper2_s1/probes.py asymmetry <v_y> <slope>
    OMP_NUM_THREADS=1 python scripts/digit_ppo/paper2_s1/probes.py saturation <v_y> <slope>
    OMP_NUM_THREADS=1 python scripts/digit_ppo/paper2_s1/probes.py slip <v_y> <slope>
    OMP_NUM_THREADS=1 python scripts/digit_ppo/paper2_s1/probes.py friction <slope>
    OMP_NUM_THREADS=1 python scripts/digit_ppo/paper2_s1/probes.py steps <slope>

- asymmetry: 4 worlds, compiled TSID, switch schedule; how many fall, and each world's mean walked
  v_y over the last 4.5 s (a fallen world's value is meaningless).
- saturation: 2 worlds, Python TSID, switch schedule, 170 HL steps; per motor the fraction of the
  ticks from 3 s on at >= 99 % of its limit (those above 0.5 %) and the mean |tau| / limit (those
  above 0.3).
- slip: 1 world, compiled TSID, switch schedule; at each stance change the old stance foot's yaw
  change over its stance [deg] and how far its body origin moved horizontally [mm] (last 12).
- friction: 1 world at (0.5, 0) for 180 HL steps; at every tick from HL step 60 on where a foot's
  normal force is above 50 N, |f_t| / f_n of its summed contact force (the per-tick hook makes the
  env run its Python tick loop, the Python TSID).
- steps: 1 world at (0.5, 0); for the last 8 steps, the stance leg, the step's last HL action
  (mirrored left-stance frame: p_sw_x, p_sw_y relative to the CoM [m], pitch, dh) and the
  observation then (x, y [m], L_x, L_y [kg m^2/s], e_vx, e_vy [m/s]). A symmetric gait repeats
  every step; a limp alternates.
- policy_steps <slope> [v_y]: the same read-out for a trained actor (POLICY=<checkpoint>, default
  results/digit_ppo/paper2_s1/best_actor.pt), 4 worlds at (0.5, v_y) for 9 s.

- alip_falls <v_x> <v_y> <slope>: 4 worlds of the ALIP planner with the Python TSID for 9 s at
  (v_x, v_y): when each falls, and the walked v_x over the last 4.5 s of those that do not.
- alip_grid: the ALIP planner with the compiled TSID, 4 worlds for 9 s in each of 14 cells
  (v_x, v_y, slope): the three downhill cells that fall, the downhill, uphill and flat cells that
  do not, and fast walking on flat ground (GRID); the falls per cell and the walked (v_x, v_y) of
  the survivors over the last 4.5 s. TSID='{"kp_swing": 1600, "kd_swing": 80}' and
  GAIT='{"late_descent_speed": 0.5}' (JSON in the environment) override the TSID and gait
  settings, so one grid compares a low-level variant against the defaults.
- policy_falls <slope>: a trained actor (POLICY as above), 4 worlds for 9 s at each of the commands
  (0.5, +0.5), (0.5, -0.5), (0.5, 0), (1, 0), (-0.5, 0), (0, 0) m/s: how many worlds fall, and when.

In the environment: FIRST_STANCE=right (or random) starts every world on that leg instead of the
left (SpatialConfig.first_stance); UPRIGHT_START=1 starts upright on the slope
(SpatialConfig.upright_start); HEIGHT_FOLLOWS_SLOPE=1 holds the base height above the ground under
the base (GaitConfig.height_follows_slope). The defaults are the env's.
"""

import json
import os
import sys

import mujoco
import numpy as np

from envs import make_env
from envs.trajectory import TrajectoryRecorder
from tsl_rl.planners import alip3d_planner_for


def start_kw() -> dict:
    """The env settings the environment variables ask for (the module docstring)."""
    kw = {"first_stance": os.environ.get("FIRST_STANCE", "left")}
    if os.environ.get("UPRIGHT_START", "0") == "1":
        kw["upright_start"] = True
    if os.environ.get("HEIGHT_FOLLOWS_SLOPE", "0") == "1":
        kw["gait"] = {"height_follows_slope": True}
    return kw


def policy_path() -> str:
    """The trained actor the policy probes read: POLICY, default results/digit_ppo/paper2_s1/best_actor.pt."""
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
    return os.environ.get("POLICY", os.path.join(root, "results", "digit_ppo", "paper2_s1", "best_actor.pt"))


def walk(worlds: int, slope: float, vy: float | None = None, **env_kw):
    """(env, planner, first tensordict): (0.5, 0) m/s, then (0.5, vy) from 3 s if vy is given."""
    profile = ((0.0, 0.5, 0.0),) if vy is None else ((0.0, 0.5, 0.0), (3.0, 0.5, vy))
    env = make_env("digit", num_worlds=worlds, speed_profile=profile, slope_range_deg=(slope, slope),
                   **start_kw(), **env_kw)
    planner = alip3d_planner_for(env)
    env.set_seed(0)
    return env, planner, env.reset()


def asymmetry(vy: float, slope: float) -> None:
    env, planner, td = walk(4, slope, vy)
    fell, vys = np.zeros(4, bool), []
    for t in range(300):
        td = env.step(planner(td))["next"]
        fell |= td["terminated"].numpy().reshape(-1)
        if t >= 150:
            vys.append(env.info["v_avg"][:, 1].copy())
        if fell.all():
            break
    print(f"v_y {vy:+.1f} m/s on {slope:+.0f} deg: {fell.sum()} of 4 fell; mean walked v_y over the last 4.5 s "
          f"{np.mean(vys, 0).round(2) if vys else None}")


def saturation(vy: float, slope: float) -> None:
    env, planner, td = walk(2, slope, vy, low_level="python")
    rec = TrajectoryRecorder(env)
    fell, steps = np.zeros(2, bool), 0
    while steps < 170 and not fell.all():
        td = env.step(planner(td))["next"]
        fell |= td["terminated"].numpy().reshape(-1)
        steps += 1
    a = rec.arrays()
    tau, lim = a["tick/tau"], env.model.actuator_ctrlrange[:, 1]
    late = a["tick/hl_step"] >= 100
    names = [env.model.actuator(k).name for k in range(env.model.nu)]
    sat = (np.abs(tau[late]) >= 0.99 * lim).mean(0)
    load = (np.abs(tau[late]) / lim).mean(0)
    print(f"v_y {vy:+.1f} m/s on {slope:+.0f} deg: {fell.sum()} of 2 fell in {steps} HL steps; "
          f"fallback ticks {a['tick/fallback'][late].mean():.3f}")
    print("  saturated:", {n: round(float(s), 3) for n, s in zip(names, sat, strict=True) if s > 0.005})
    print("  mean |tau| / limit:", {n: round(float(x), 2) for n, x in zip(names, load, strict=True) if x > 0.3})


def slip(vy: float, slope: float) -> None:
    env, planner, td = walk(1, slope, vy)
    w = env.worlds[0]
    feet = [w.m.body(n).id for n in ("toe_roll_l", "toe_roll_r")]

    def yaw(body: int) -> float:
        R = w.d.xmat[body].reshape(3, 3)
        return float(np.degrees(np.arctan2(R[1, 0], R[0, 0])))

    prev = int(env.stance[0])
    start, pos0, rows = yaw(feet[prev]), w.d.xpos[feet[prev]].copy(), []
    for t in range(200):
        td = env.step(planner(td))["next"]
        st = int(env.stance[0])
        if st != prev:  # the old stance foot lifts off
            moved = float(np.linalg.norm(w.d.xpos[feet[prev]][:2] - pos0[:2])) * 1000
            rows.append(f"t {0.03 * (t + 1):.2f} s, {'LR'[prev]} stance: yaw {yaw(feet[prev]) - start:+.2f} deg, "
                        f"slide {moved:.1f} mm")
            prev, start, pos0 = st, yaw(feet[st]), w.d.xpos[feet[st]].copy()
        if bool(td["terminated"][0]):
            break
    print(f"v_y {vy:+.1f} m/s from 3 s on {slope:+.0f} deg:")
    print("\n".join(rows[-12:]))


def friction(slope: float) -> None:
    env, planner, td = walk(1, slope)
    w = env.worlds[0]
    ratio, normal = {0: [], 1: []}, {0: [], 1: []}
    f6 = np.zeros(6)

    def hook(d):
        if env.episode_step[0] < 60:
            return
        for leg in (0, 1):
            total = np.zeros(3)
            for i in range(d.ncon):
                c = d.contact[i]
                if w.foot_geom[leg] in (c.geom1, c.geom2) and w.floor_geom in (c.geom1, c.geom2):
                    mujoco.mj_contactForce(w.m, d, i, f6)
                    total += f6[:3]
            if total[0] > 50.0:
                ratio[leg].append(np.hypot(total[1], total[2]) / total[0])
                normal[leg].append(total[0])

    w.on_step = hook
    for _ in range(180):
        td = env.step(planner(td))["next"]
    for leg in (0, 1):
        u = np.array(ratio[leg])
        print(f"{'LR'[leg]} foot: {len(u)} ticks, |f_t| / f_n mean {u.mean():.3f}, 95th percentile "
              f"{np.percentile(u, 95):.3f}, mean f_n {np.mean(normal[leg]):.0f} N")


def steps(slope: float) -> None:
    env, planner, td = walk(1, slope)
    prev, last, rows = int(env.stance[0]), None, []
    for _ in range(200):
        td = planner(td)
        step = (td["action"][0].numpy().copy(), td["observation"][0].numpy().copy())
        td = env.step(td)["next"]
        if int(env.stance[0]) != prev:  # the step of stance `prev` ended: its last action and state
            rows.append(f"{'LR'[prev]} stance: action {last[0].round(3)}, observation {last[1][:6].round(3)}")
            prev = int(env.stance[0])
        last = step
    print(f"{slope:+.0f} deg:")
    print("\n".join(rows[-8:]))


def policy_steps(slope: float, vy: float = 0.0) -> None:
    """A trained actor (POLICY in the environment, default results/digit_ppo/paper2_s1/best_actor.pt) at (0.5, v_y)
    for 9 s, 4 worlds, seed 0: per world, the mean CoM x relative to the stance sole in the last HL
    step of each left and right stance over the last 5 s (a limp: one negative, one large), and
    whether it fell."""
    from envs import EnvFactory  # noqa: PLC0415
    from tsl_rl.experiment import run_policy  # noqa: PLC0415

    ck = policy_path()
    logs, env, _ = run_policy(ck, "digit", 4, 0, env_factory=EnvFactory, speed_profile=((0.0, 0.5, vy),),
                              slope_range_deg=(slope, slope), **start_kw())
    st, x, fell = logs["info/stance"][..., 0], logs["observation"][..., 0], logs["terminated"].reshape(
        len(logs["terminated"]), 4, -1).any((0, 2))
    # the observation before each stance change (the last HL step of a stance), from 4 s on
    rows = []
    for w in range(4):
        ends = {0: [], 1: []}
        for t in range(int(4.0 / env.dt_hl), len(st) - 1):
            if st[t + 1, w] != st[t, w]:
                ends[int(st[t, w])].append(float(x[t, w]))
        rows.append(f"world {w}: fell {bool(fell[w])}, end-of-stance CoM x rel. sole L {np.mean(ends[0]):+.3f} "
                    f"R {np.mean(ends[1]):+.3f} m ({len(ends[0])} / {len(ends[1])} steps)")
    print(f"{ck} at (0.5, {vy:+.1f}) m/s on {slope:+.0f} deg:")
    print("\n".join(rows))


def alip_walk(vx: float, vy: float, slope: float, **env_kw):
    """4 worlds of the ALIP planner for 9 s at (v_x, v_y) on `slope`: when each fell (-1: not) and
    the walked (v_x, v_y) of each world over the last 4.5 s (nan when it fell before)."""
    env = make_env("digit", num_worlds=4, speed_profile=((0.0, vx, vy),), slope_range_deg=(slope, slope), **env_kw)
    planner = alip3d_planner_for(env)
    env.set_seed(0)
    td, fell, vs = env.reset(), np.full(4, -1.0), []
    for t in range(300):
        td = env.step(planner(td))["next"]
        fell[(fell < 0) & td["terminated"].numpy().reshape(-1)] = (t + 1) * env.dt_hl
        if t >= 150:
            vs.append(env.info["v_avg"][:, :2].copy())
        if (fell >= 0).all():
            break
    return fell, np.mean(vs, 0) if vs else np.full((4, 2), np.nan)


def alip_falls(vx: float, vy: float, slope: float) -> None:
    fell, walked = alip_walk(vx, vy, slope, low_level="python", **start_kw())
    print(f"({vx:+.1f}, {vy:+.1f}) m/s on {slope:+.0f} deg, {start_kw()}: {int((fell >= 0).sum())} of 4 fall "
          f"(at {np.round(fell[fell >= 0], 2)} s); walked v_x {np.round(walked[fell < 0, 0], 2)} m/s")


GRID = ((0.5, 0.5, -10), (0.5, -0.5, -10), (-0.5, 0, -10), (1, 0, -10), (0, 0, -10), (0.5, 0, -10),
        (1, 0, 10), (0.5, 0.5, 10), (-0.5, 0, 10), (1, 0, 0), (0.5, 0.5, 0), (-1, 0, 0), (1.5, 0, 0),
        (0.5, -0.5, -5))  # (v_x m/s, v_y m/s, slope deg)


def alip_grid() -> None:
    tsid, gait = json.loads(os.environ.get("TSID", "{}")), json.loads(os.environ.get("GAIT", "{}"))
    kw = start_kw()
    gait = {**kw.pop("gait", {}), **gait}
    total, cells = 0, []
    for vx, vy, slope in GRID:
        fell, walked = alip_walk(vx, vy, slope, low_level="compiled", tsid=tsid, gait=gait, **kw)
        n = int((fell >= 0).sum())
        total += n
        cell = f"({vx:+.1f}, {vy:+.1f}, {slope:+d} deg): {n}"
        if (fell < 0).any():
            w = walked[fell < 0].mean(0)
            cell += f" v ({w[0]:+.2f}, {w[1]:+.2f})"
        cells.append(cell)
    print(f"TSID {tsid}, gait {gait}, {kw}: {total} of {4 * len(GRID)} worlds fall\n  " + "\n  ".join(cells))


def policy_falls(slope: float) -> None:
    from envs import EnvFactory  # noqa: PLC0415
    from tsl_rl.experiment import run_policy  # noqa: PLC0415

    ck = policy_path()
    print(f"{ck} on {slope:+.0f} deg, {start_kw()}:")
    for vx, vy in ((0.5, 0.5), (0.5, -0.5), (0.5, 0.0), (1.0, 0.0), (-0.5, 0.0), (0.0, 0.0)):
        logs, env, _ = run_policy(ck, "digit", 4, 0, env_factory=EnvFactory, speed_profile=((0.0, vx, vy),),
                                  slope_range_deg=(slope, slope), **start_kw())
        term = logs["terminated"].reshape(len(logs["terminated"]), 4, -1).any(2)
        when = [f"{(np.argmax(term[:, w]) + 1) * env.dt_hl:.1f}" for w in range(4) if term[:, w].any()]
        print(f"  ({vx:+.1f}, {vy:+.1f}) m/s: {len(when)} of 4 fall (at {', '.join(when) or '-'} s)")


PROBES = {"asymmetry": asymmetry, "saturation": saturation, "slip": slip, "friction": friction, "steps": steps,
          "policy_steps": policy_steps, "policy_falls": policy_falls,
          "alip_falls": alip_falls, "alip_grid": alip_grid}

if __name__ == "__main__":
    if len(sys.argv) < 2 or sys.argv[1] not in PROBES:
        raise SystemExit(f"usage: probes.py {{{','.join(PROBES)}}} ARGS (see the docstring); got {sys.argv[1:]}")
    PROBES[sys.argv[1]](*(float(a) for a in sys.argv[2:]))
