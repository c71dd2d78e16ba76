"""Are a planar robot's push falls torque-bound? The push grid's worst pushes (-80, -60, +60 N for
1 and 3 s, 2 worlds each, from a touchdown after 2 s, v_d 0.5 m/s held, flat) under the Python
reference FL with every actuator's torque limit multiplied by SCALE (the FL's clip and MuJoCo's
ctrlrange both), for the ALIP planner or a checkpoint's actor. Prints, per duration, which worlds
fall within 3 s after the push ends.

    OMP_NUM_THREADS=1 python scripts/rabbit_slope/push_torque_probe.py {alip,CHECKPOINT} SCALE [ROBOT [LOW_LEVEL]]

ROBOT (default rabbit) is used with `alip`; a checkpoint runs on its own robot (pass any ROBOT
to reach LOW_LEVEL). LOW_LEVEL (default `reference`) runs the same pushes on another low level
(`fast`, `idqp`), at SCALE 1 only. Worlds are seeded
with 12345 (a checkpoint) or 0 (ALIP), never a held-out seed.
"""

import sys

import numpy as np
from alip_push_falls import scale_limits  # this folder's, on sys.path as the script's own

from envs import EnvFactory, make_env
from tsl_rl.experiment import run_policy
from tsl_rl.planners import alip_planner_for
from tsl_rl.rollout import PushAtPhase

FORCES = np.repeat([-80.0, -60.0, 60.0], 2)  # N
DURATIONS = (1.0, 3.0)  # s
WARMUP_S, SURVIVE_S, V_D = 2.0, 3.0, 0.5


def falls(source: str, scale: float, robot: str, duration: float, low_level: str) -> np.ndarray:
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


def main(source: str, scale: float, robot: str, low_level: str) -> None:
    if not scale > 0 or (scale != 1 and low_level != "reference"):
        raise SystemExit(f"SCALE must be > 0, and 1 unless LOW_LEVEL is reference; got {scale} on {low_level!r}")
    for d in DURATIONS:
        fell = falls(source, scale, robot, d, low_level)
        print(f"{source} {low_level}, torque limits x{scale:g}, push {d} s: "
              + " ".join(f"{f:+.0f} N {'fell' if x else 'ok'}" for f, x in zip(FORCES, fell, strict=True)), flush=True)


if __name__ == "__main__":
    if len(sys.argv) not in (3, 4, 5):
        raise SystemExit(__doc__)
    main(sys.argv[1], float(sys.argv[2]), *(sys.argv[3:] + ["rabbit", "reference"][len(sys.argv) - 3:]))
