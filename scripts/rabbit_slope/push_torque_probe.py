"""Are a planar robot's push falls torque-bound, or bound by the swing-foot range? The push grid's
worst pushes (-80, -60, +60 N for 1 and 3 s, 2 worlds each, from a touchdown after 2 s, v_d
0.5 m/s held, flat) for the ALIP planner or a checkpoint's actor, with every actuator's torque
limit multiplied by --torque-scale (the Python reference FL's clip and MuJoCo's ctrlrange both),
on another low level (--low-level, at scale 1), or with the ALIP planner's swing-x clip widened to
+-(--swing-bound) m. Prints, per duration, which worlds fall within 3 s after the push ends.

    OMP_NUM_THREADS=1 python scripts/rabbit_slope/push_torque_probe.py {alip,CHECKPOINT} [--torque-scale 4]
        [--robot rabbit] [--low-level reference] [--swing-bound 0.6]

--robot is used with `alip`; a checkpoint runs on its own robot. Worlds are seeded with 12345 (a
checkpoint: fig_force_push's push_cell) or 0 (ALIP: alip_push_falls.py), never a held-out seed.
"""

import argparse
import functools
import sys
from pathlib import Path

import numpy as np
from alip_push_falls import SURVIVE_S, WARMUP_S, alip_push_falls, scale_limits  # this folder's

from tsl_rl import checkpoint as ckpt_io

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "recipes"))
from fig_force_push import push_cell  # noqa: E402

FORCES = np.repeat([-80.0, -60.0, 60.0], 2)  # N
DURATIONS = (1.0, 3.0)  # s
V_D = 0.5  # m/s


def falls(source: str, scale: float, robot: str, duration: float, low_level: str,
          swing_bound: float | None) -> np.ndarray:
    """Per world of FORCES: whether it fell within SURVIVE_S after its push ended."""
    if source == "alip":
        return np.isfinite(alip_push_falls(robot, FORCES, duration, V_D, low_level, scale, swing_bound))
    robot = ckpt_io.resolve_env(source, "", ckpt_io.load(source))
    prepare = functools.partial(scale_limits, scale=scale) if scale != 1 else None
    rows = push_cell(source, robot, FORCES.tolist(), duration, 0.0, 2, V_D, WARMUP_S, SURVIVE_S, 12345, "",
                     env_overrides={"low_level": low_level}, prepare=prepare)["rows"]
    return np.array([not r["survived"] for r in rows])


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
