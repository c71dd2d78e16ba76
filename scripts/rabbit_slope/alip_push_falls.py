"""The ALIP planner (the model-based foot placement, no learning) under the push grid's forces on
flat ground: per force and duration, how many of WORLDS worlds (seed 0, the C low level) fall
within 3 s after the push ends, and when. The push starts at the first touchdown after 2 s, at the
held command v_d (default 0.5 m/s, the push grid's). It tells which pushes the low level and a
foot-placement law can survive at all, against which the HL policy's push survival reads.

    OMP_NUM_THREADS=1 python scripts/rabbit_slope/alip_push_falls.py {rabbit,walker2d} [V_D] [--force-aware]
        [--step-duration T]

--force-aware: the planner is told the force acting now (an oracle, as a disturbance observer would
estimate it). A horizontal force F applied h above the contact (at the base body's CoM; RABBIT's
torso CoM is 0.24 m above the hip) adds F h to dL/dt = m g x, so the ALIP with it is the plain ALIP
about a contact shifted by d = F h / (m g): the planner predicts
with x + d and lands the foot d further (`ForceAwareALIP`). It tells whether foot placement that
knows the push survives where the plain law falls, i.e. whether an HL policy that infers the force
could. --step-duration: the gait's step duration T [s] instead of the robot's (RABBIT 0.4 s).

`... {rabbit,walker2d} trace <F> <duration> [V_D] [TORQUE_SCALE] [--force-aware]`: one world (the
Python reference FL, its torque limits times TORQUE_SCALE, default 1) per HL step from 0.5 s before the
push until it falls: time, stance leg, gait phase, torso pitch [rad],
base height above the stance contact [m], CoM x ahead of the stance contact [m], walked v_avg
[m/s], the planner's swing-foot x [m] and the ticks of the HL step at a torque limit.
"""

import argparse
import sys
from dataclasses import replace

import numpy as np
import torch

from envs import make_config, make_env
from tsl_rl.planners import alip_planner_for
from tsl_rl.rollout import PushAtPhase, rollout

FORCES = (-80.0, -60.0, -40.0, -20.0, 20.0, 40.0, 60.0)  # N, the push grid's without its 0 N column
DURATIONS = (0.15, 0.5, 1.0, 2.0, 3.0)  # s
WORLDS = 2
WARMUP_S, SURVIVE_S = 2.0, 3.0


class ForceAwareALIP:
    """The ALIP planner of `env` told the horizontal push force acting on each world now: it plans
    about the contact shifted by d = F h / (m g) (the moment F h of a force applied h above the
    contact, at the base body's CoM, is m g d), so it predicts with x + d and lands the foot d
    further than the plain law."""

    def __init__(self, env, planner):
        self.env, self.planner = env, planner

    def __call__(self, td):
        cfg, worlds = self.planner.cfg, self.env.worlds
        force = np.array([w.push_force[0] if w.push_window[0] <= w.d.time < w.push_window[1] else 0.0
                          for w in worlds])
        # the force acts at the base body's CoM (MuJoCo's xfrc_applied): its height above the stance contact
        arm = np.array([w.d.xipos[w.base_body][2] - w.contact_point(g.stance)[2]
                        for w, g in zip(worlds, self.env.gaits, strict=True)])
        shift = force * arm / (cfg.mass * 9.81)
        obs = td.get("observation").clone()
        obs[:, 0] += torch.as_tensor(shift, dtype=obs.dtype)
        td.set("observation", obs)
        self.planner(td)
        action = td.get("action").cpu().numpy().astype(float)
        action[:, 0] += shift
        action = np.clip(action, self.planner.low, self.planner.high)
        td.set("action", torch.as_tensor(action, dtype=torch.float32, device=td.device))
        return td


def alip_push_falls(robot: str, forces, duration: float, vx: float, low_level: str = "fast",
                    torque_scale: float = 1.0, swing_bound: float | None = None,
                    force_aware: bool = False, step_duration: float | None = None) -> np.ndarray:
    """The ALIP planner under one push per world (forces [N], `duration` s, from the first touchdown
    after WARMUP_S, v_d = vx held, flat, seed 0): per world, the seconds from its push start to its
    first fall within SURVIVE_S after the push ends (nan: no fall there). torque_scale != 1 needs the
    reference low level (scale_limits); swing_bound widens the planner's swing-x clip to +-bound m;
    force_aware plans with the acting force (ForceAwareALIP); step_duration replaces the gait's T [s]."""
    gait = {} if step_duration is None else {"gait": replace(make_config(robot).gait, step_duration=step_duration)}
    env = make_env(robot, num_worlds=len(forces), low_level=low_level, speed_range=(vx, vx), speed_resample_prob=0.0,
                   **gait)
    if torque_scale != 1:
        scale_limits(env, torque_scale)
    planner = alip_planner_for(env)
    if swing_bound is not None:
        planner.low, planner.high = planner.low.copy(), planner.high.copy()
        planner.low[0], planner.high[0] = -swing_bound, swing_bound
    if force_aware:
        planner = ForceAwareALIP(env, planner)
    push = PushAtPhase(env, forces, duration, 0.0, WARMUP_S)
    steps = int(np.ceil((WARMUP_S + 3 * env.cfg.gait.step_duration + duration + SURVIVE_S) / env.dt_hl)) + 1
    term = rollout(env, planner, steps, seed=0, stop_on_done=False, on_step=push)["terminated"][..., 0].astype(bool)
    t = np.arange(1, steps + 1)[:, None] * env.dt_hl
    hit = term & (t <= push.start_s + duration + SURVIVE_S + 1e-9)  # nan start: never pushed, never judged
    return np.where(hit.any(0), t[hit.argmax(0), 0], np.nan) - push.start_s


def main(robot: str, vx: float, force_aware: bool = False, step_duration: float | None = None) -> None:
    kind = "force-aware ALIP planner (told the acting force)" if force_aware else "ALIP planner"
    if step_duration is not None:
        kind += f", step duration {step_duration} s"
    print(f"{robot}, {kind} + C low level, v_d {vx} m/s, flat; per cell: worlds fallen of {WORLDS} "
          f"(seconds from the push start to the fall)")
    print("| F [N] | " + " | ".join(f"{d} s" for d in DURATIONS) + " |")
    cells = {}
    for d in DURATIONS:
        late = alip_push_falls(robot, np.repeat(FORCES, WORLDS), d, vx, force_aware=force_aware,
                               step_duration=step_duration).reshape(len(FORCES), WORLDS)
        for f, x in zip(FORCES, late, strict=True):
            x = x[np.isfinite(x)]
            cells[f, d] = f"{x.size}" + (f" ({', '.join(f'{y:.2f}' for y in x)})" if x.size else "")
    for f in FORCES:
        print(f"| {f:+.0f} | " + " | ".join(cells[f, d] for d in DURATIONS) + " |", flush=True)
    pushed = sum(int(c.split()[0]) for c in cells.values())
    print(f"survived {1 - pushed / (len(FORCES) * len(DURATIONS) * WORLDS):.1%} of the pushed worlds")


def scale_limits(env, scale: float) -> None:
    """Multiply the torque limits of a TaskSpaceEnv on the reference low level by `scale`: the FL's
    clip and MuJoCo's ctrlrange."""
    if not scale > 0:
        raise ValueError(f"torque scale must be > 0, got {scale}")
    for model in {id(w.m): w.m for w in env.worlds}.values():
        model.actuator_ctrlrange[:] *= scale
    env._controller.limit = env._controller.limit * scale


def trace(robot: str, force: float, duration: float, vx: float = 0.5, torque_scale: float = 1.0,
          force_aware: bool = False) -> None:
    env = make_env(robot, num_worlds=1, low_level="reference", speed_range=(vx, vx), speed_resample_prob=0.0)
    scale_limits(env, torque_scale)
    planner, w = alip_planner_for(env), env.worlds[0]
    if force_aware:
        planner = ForceAwareALIP(env, planner)
    push = PushAtPhase(env, [force], duration, 0.0, WARMUP_S)
    env.set_seed(0)
    td = env.reset()
    for k in range(int((WARMUP_S + 3 * env.cfg.gait.step_duration + duration + SURVIVE_S) / env.dt_hl) + 1):
        push(k, td)
        action = planner(td)
        td = env.step(action)["next"]
        g = env.gaits[0]
        if w.d.time >= np.nan_to_num(push.start_s[0], nan=np.inf) - 0.5:
            c, v = w.contact_point(g.stance), float(np.asarray(env.info["v_avg"])[0, 0])
            print(f"t {w.d.time - push.start_s[0]:+5.2f} s  stance {g.stance}  phase {g.phase:.2f}  "
                  f"pitch {w.torso_pitch():+.3f}  h {w.base_pos()[2] - c[2]:.3f}  com-x {w.com()[0] - c[0]:+.3f}  "
                  f"v_avg {v:+.2f}  swing x {float(action['action'][0, 0]):+.3f}  "
                  f"saturated ticks {int(np.asarray(env.info['saturated'])[0, 0])}")
        if bool(td["terminated"].any()):
            print("fell")
            break


if __name__ == "__main__":
    if len(sys.argv) > 2 and sys.argv[2] == "trace":
        args = [a for a in sys.argv[3:] if a != "--force-aware"]
        if len(args) not in (2, 3, 4):
            raise SystemExit(__doc__)
        trace(sys.argv[1], *map(float, args), force_aware="--force-aware" in sys.argv[3:])
    else:
        parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
        parser.add_argument("robot", choices=("rabbit", "walker2d"))
        parser.add_argument("v_d", nargs="?", type=float, default=0.5, help="held speed command [m/s]")
        parser.add_argument("--force-aware", action="store_true")
        parser.add_argument("--step-duration", type=float, default=None)
        a = parser.parse_args()
        if a.step_duration is not None and not a.step_duration > 0:
            parser.error(f"--step-duration must be > 0 s, got {a.step_duration}")
        main(a.robot, a.v_d, force_aware=a.force_aware, step_duration=a.step_duration)
