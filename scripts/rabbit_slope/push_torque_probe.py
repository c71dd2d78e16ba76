"""Are a planar robot's push falls torque-bound, or bound by the swing-foot range? The push grid's
worst pushes (-80, -60, +60 N for 1 and 3 s, 2 worlds each, from a touchdown after 2 s, v_d
0.5 m/s held, flat) for the ALIP planner or a checkpoint's actor, with every actuator's torque
limit multiplied by --torque-scale (the Python reference FL's clip and MuJoCo's ctrlrange both),
on another low level (--low-level, at scale 1), or with the ALIP planner's swing-x clip widened to
+-(--swing-bound) m. Prints, per duration, which worlds fall within 3 s after the push ends.

    OMP_NUM_THREADS=1 python scripts/rabbit_slope/push_torque_probe.py {alip,CHECKPOINT} [--torque-scale 4]
        [--robot rabbit] [--low-level reference] [--swing-bound 0.6]

--robot is used with `alip`; a checkpoint runs on its own robot. Worlds are seeded with 12345 (a
checkpoint) or 0 (ALIP), never a held-out seed.
"""

import argparse

import numpy as np
from alip_push_falls import scale_limits  # this folder's, on sys.path as the script's own

from envs import EnvFactory, make_env
from tsl_rl.experiment import run_policy
from tsl_rl.planners import alip_planner_for
from tsl_rl.rollout import PushAtPhase

FORCES = np.repeat([-80.0, -60.0, 60.0], 2)  # N
DURATIONS = (1.0, 3.0)  # s
WARMUP_S, SURVIVE_S, V_D = 2.0, 3.0, 0.5


def falls(source: str, scale: float, robot: str, duration: float, low_level: str,
          swing_bound: float | None) -> np.ndarray:
    steps = int(np.ceil((WARMUP_S + 1.2 + duration + SURVIVE_S) * 33.34)) + 1
    push = {}

    def hook(env):
        if scale != 1:
            scale_limits(env, scale)
        push["p"] = PushAtPhase(env, FORCES, duration, 0.0, WARMUP_S)
        return push["p"]

    if source == "alip":
        env = make_env(robot, num_worlds=len(FORCES), low_level=low_level, speed_range=(V_D, V_D),
                       speed_resample_prob=0.0)
        planner, on_step = alip_planner_for(env), hook(env)
        if swing_bound is not None:
            planner.low, planner.high = planner.low.copy(), planner.high.copy()
            planner.low[0], planner.high[0] = -swing_bound, swing_bound
        env.set_seed(0)
        td, term = env.reset(), []
        for k in range(steps):
            on_step(k, td)
            td = env.step(planner(td))["next"]
            term.append(td["terminated"].numpy().reshape(-1))
        term = np.asarray(term, bool)
    else:
        logs, env, _ = run_policy(source, "", len(FORCES), 12345, env_factory=EnvFactory, on_step=hook,
                                  speed_range=(V_D, V_D), speed_resample_prob=0.0, episode_steps=steps,
                                  low_level=low_level)
        term = logs["terminated"][..., 0].astype(bool)
    t = np.arange(1, term.shape[0] + 1) * env.dt_hl
    return np.array([term[t <= push["p"].start_s[i] + duration + SURVIVE_S + 1e-9, i].any()
                     for i in range(len(FORCES))])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("source", help="'alip' or a checkpoint path")
    ap.add_argument("--torque-scale", type=float, default=1.0)
    ap.add_argument("--robot", default="rabbit")
    ap.add_argument("--low-level", default="reference")
    ap.add_argument("--swing-bound", type=float, default=None, help="ALIP only: swing-x clip [m]")
    a = ap.parse_args()
    if not a.torque_scale > 0 or (a.torque_scale != 1 and a.low_level != "reference"):
        ap.error(f"--torque-scale must be > 0, and 1 unless --low-level is reference; got {a.torque_scale} "
                 f"on {a.low_level!r}")
    if a.swing_bound is not None and (a.source != "alip" or not a.swing_bound > 0):
        ap.error(f"--swing-bound needs source 'alip' and a bound > 0, got {a.swing_bound} for {a.source!r}")
    for d in DURATIONS:
        fell = falls(a.source, a.torque_scale, a.robot, d, a.low_level, a.swing_bound)
        extra = f", swing x within +-{a.swing_bound} m" if a.swing_bound is not None else ""
        print(f"{a.source} {a.low_level}, torque limits x{a.torque_scale:g}{extra}, push {d} s: "
              + " ".join(f"{f:+.0f} N {'fell' if x else 'ok'}" for f, x in zip(FORCES, fell, strict=True)), flush=True)


if __name__ == "__main__":
    main()
