"""Does Digit's TSID hold the base height at speed? The ALIP planner walks one world at a constant
v_x on flat ground under the Python TSID (the per-tick loop, so every tick's height reference,
base height and stance normal force are seen); prints the walked speed, the base height's largest
rise above its reference, the largest stance normal force over m g, and both over the last second:

    python scripts/digit_ppo/height_tracking.py [--vx 1.5] [--seconds 6] [--tsid '{"w_height": 10}']

(--tsid: TSIDConfig overrides, JSON; about 1 min per 6 s). A tick in double support counts both
feet's normal forces.
"""

import argparse
import json

import numpy as np

import envs
from tsl_rl.control.interface import SpatialLowLevel
from tsl_rl.planners import alip3d_planner_for


class _Recorder(SpatialLowLevel):
    """The env's TSID, recording (time, height reference, base height, stance normal force) per tick."""

    def __init__(self, env):
        self.inner, self.env, self.rows = env.controller, env, []

    def control(self, world, stance, references):
        tau, saturated = self.inner.control(world, stance, references)
        w, wrench = self.env.worlds[0], self.inner.last_wrench
        fz = {"left": wrench[2], "right": wrench[8]}.get(stance, wrench[2] + wrench[8])
        self.rows.append((w.d.time, references.base_height, w.d.site_xpos[w.m.site("base").id][2], fz))
        return tau, saturated

    def reset(self, world=None):
        self.inner.reset(world)

    @property
    def last_fallback(self):
        return self.inner.last_fallback


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--vx", type=float, default=1.5)
    ap.add_argument("--seconds", type=float, default=6.0)
    ap.add_argument("--tsid", default="{}", help="TSIDConfig overrides as JSON")
    args = ap.parse_args()
    tsid = json.loads(args.tsid)
    env = envs.make_env("digit", num_worlds=1, low_level="python", speed_profile=((0.0, args.vx, 0.0),),
                        slope_range_deg=(0.0, 0.0), **({"tsid": tsid} if tsid else {}))
    rec = _Recorder(env)
    env.controller = rec
    planner = alip3d_planner_for(env)
    env.set_seed(0)
    td, v, fell = env.reset(), 0.0, False
    for _ in range(int(round(args.seconds / env.dt_hl))):
        td = env.step(planner(td))["next"]
        v = float(td["info", "v_avg"][0, 0])
        if td["terminated"].any():
            fell = True
            break
    r = np.array(rec.rows)
    mg = env.worlds[0].mass * 9.81
    rise, last = r[:, 2] - r[:, 1], r[-1000:]
    print(f"v_x {args.vx} m/s, tsid {tsid or 'default'}: walked v_avg {v:.2f} m/s, fell {fell}; base above its "
          f"reference by up to {rise.max():.3f} m (last 1 s {(last[:, 2] - last[:, 1]).max():.3f}), stance normal "
          f"force up to {r[:, 3].max() / mg:.2f} m g (last 1 s {last[:, 3].max() / mg:.2f})")


if __name__ == "__main__":
    main()
