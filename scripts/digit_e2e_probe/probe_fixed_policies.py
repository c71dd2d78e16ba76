"""digit_e2e diagnosis: what the env's reward and dynamics give fixed, non-learned policies.

    python scripts/digit_e2e_probe/probe_fixed_policies.py      (from the repository root, ~1 min)

(a) the reference gait's PD targets replayed from the reference state (action_residual, zero
    offset): can the PD servos follow the reference at all?
(b) constant targets at the reference's mean motor angles (the absolute-target action's centre);
(c) the replay from the nominal stand (init "stand");
(d) the reward a perfectly still stand would earn per step, against a perfect walk (1.0), from the
    stand's r_joint against the reference cycle, for the speed-reward widths 1.0 and 0.5 m/s and
    the joint widths 0.3 and 0.1 rad.
8 worlds, seed 123, flat ground, constant commands, 300 HL steps.
"""

import numpy as np
import torch

from envs import make_env

TERMS = ("r_orient", "r_joint", "r_vx", "r_vy")
for name, kw, act in [("(a) reference replay", dict(action_residual=True), "zero"),
                      ("(b) constant mean angles", dict(action_residual=False), "mean"),
                      ("(c) replay from the stand", dict(action_residual=True, init="stand"), "zero")]:
    for v in (0.8, 0.0):
        env = make_env("digit_e2e", num_worlds=8, speed_range=(v, v), speed_range_y=(0.0, 0.0),
                       speed_resample_prob=0.0, slope_range_deg=(0.0, 0.0), **kw)
        env.set_seed(123)
        td = env.reset()
        n = env.action_spec.shape[-1]
        if act == "zero":
            a = torch.zeros(8, n)
        else:
            lo, hi = env.action_spec.space.low, env.action_spec.space.high
            a = ((lo + hi) / 2).expand(8, n).clone()
        alive, ret, length, terms, vx = np.ones(8, bool), np.zeros(8), np.zeros(8), [], []
        for _ in range(300):
            td["action"] = a
            out = env.step(td)["next"]
            r, d = out["reward"].numpy()[:, 0], out["done"].numpy()[:, 0]
            ret += r * alive
            length += alive
            if alive.any():
                t = np.stack([out["reward_terms", k].numpy().reshape(-1) for k in TERMS], -1)
                terms.append(t[alive].mean(0))
                vx.append(out["info", "v_avg"].numpy()[alive, 0].mean())
            alive &= ~d
            td = out
        print(f"{name:27s} v_d {v:.1f}: episode {length.mean():5.1f} HL steps, return {ret.mean():5.1f}, "
              f"reward/step {ret.sum() / length.sum():.3f}, "
              f"terms {np.round(np.mean(terms, 0), 3)} ({', '.join(TERMS)}), "
              f"v_avg {np.mean(vx):+.2f} m/s, {alive.sum()}/8 standing at the end")

env = make_env("digit_e2e", num_worlds=1, init="stand", speed_range=(0.0, 0.0), speed_range_y=(0.0, 0.0),
               slope_range_deg=(0.0, 0.0))
env.set_seed(0)
env.reset()
q = env.worlds[0].d.qpos.copy()
phases = np.linspace(0, 1, 41)[:-1]
msq = np.array([np.mean((q[env.joint_qpos] - env.reference.at(np.array([p]))[0][0, env.joint_qpos]) ** 2)
                for p in phases])
w = np.array(env.cfg.reward.reward_weights)
for sj in (0.3, 0.1):
    rj = float(np.mean(np.exp(-msq / sj**2)))
    for sv in (1.0, 0.5):
        per = [float(w @ np.array([1.0, rj, np.exp(-(v / sv) ** 2), 1.0])) for v in (0.0, 0.4, 0.8, 1.5)]
        print(f"(d) standing still, sigma_joint {sj} rad (stand's r_joint {rj:.2f}), speed width {sv} m/s: "
              f"reward/step at v_d 0 / 0.4 / 0.8 / 1.5 m/s = {' / '.join(f'{x:.2f}' for x in per)} "
              "(a perfect walk: 1.00)")
