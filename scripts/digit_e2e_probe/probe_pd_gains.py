"""digit_e2e: how long the open-loop replay of the reference gait (action_residual, zero offset)
stays up under scaled PD gains (kp x sp, kd x sd of envs.spatial_end_to_end.default_gains).
8 worlds, seed 123, v_d 0.8 m/s (the reference's speed), flat, 300 HL steps.

    python scripts/digit_e2e_probe/probe_pd_gains.py     (~1 min; output: probe_pd_gains.txt)
"""
import numpy as np
import torch

from envs import make_env
from envs.robots.digit.model import load_digit
from envs.spatial_end_to_end import default_gains

kp0, kd0 = default_gains(load_digit())
for sp, sd in [(1, 1), (2, 2), (4, 2), (4, 4), (8, 4), (8, 8)]:
    env = make_env("digit_e2e", num_worlds=8, speed_range=(0.8, 0.8), speed_range_y=(0.0, 0.0),
                   speed_resample_prob=0.0, slope_range_deg=(0.0, 0.0), action_residual=True,
                   kp=tuple(sp * k for k in kp0), kd=tuple(sd * k for k in kd0))
    env.set_seed(123)
    td = env.reset()
    alive, L, vx = np.ones(8, bool), np.zeros(8), []
    for _ in range(300):
        td["action"] = torch.zeros(8, 20)
        out = env.step(td)["next"]
        L += alive
        if alive.any():
            vx.append(out["info", "v_avg"].numpy()[alive, 0].mean())
        alive &= ~out["done"].numpy()[:, 0]
        td = out
    print(f"kp x{sp} kd x{sd}: reference replay lasts {L.mean():.1f} HL steps, v_avg {np.mean(vx):+.2f}, "
          f"{alive.sum()}/8 up at 9 s", flush=True)
