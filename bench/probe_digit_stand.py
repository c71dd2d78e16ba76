"""Probe: Digit's reset pose leans backward. In the nominal stand (envs/robots/digit/constants.py
NOMINAL, the reduced model) the CoM is ~4 cm behind both soles, so every episode starts as an
inverted pendulum falling backward, and the ALIP planner and the HL policy both walk backward for
the first second of SWEEP when told +0.5 m/s.

This probe builds a balanced stand (hip pitch, knee and toe pitch of both legs offset by a small
Gauss-Newton solve so that the CoM is over the soles' midpoint, the soles stay flat and the base
stays at the same height above them; tarsus = -knee kept), patches SpatialWorld.stand in this
process only (nothing of it is library code), and runs the 3D ALIP planner on SWEEP (5 worlds,
flat, periodic-evaluation seed 900001) under both stands.

    python bench/probe_digit_stand.py      (~1 min)

Prints the stands' CoM offsets and joint changes, and per stand: falls, the RMSE over the first
1.5 s, after it, and in all, and the speed response (tsl_rl.metrics.speed_response).
"""

import mujoco
import numpy as np

import envs
from envs import world3d
from envs.robots.digit.model import SIDES, nominal_qpos
from envs.scenarios import SWEEP
from tsl_rl.metrics import speed_response
from tsl_rl.planners import alip_planner_for
from tsl_rl.rollout import rollout

JOINTS = ("hip_pitch", "knee", "toe_pitch")  # offsets, left side (the right one negated)


def _residual(m, d, q0, x):
    """(CoM x - sole midpoint x, left sole pitch, base height above the soles - nominal's)."""
    q = q0.copy()
    for side in SIDES:
        sign = 1.0 if side == "l" else -1.0
        for name, dx in zip(JOINTS, x, strict=True):
            q[m.jnt_qposadr[m.joint(f"{name}_{side}").id]] += sign * dx
        knee = q[m.jnt_qposadr[m.joint(f"knee_{side}").id]]
        q[m.jnt_qposadr[m.joint(f"tarsus_{side}").id]] = -knee
    d.qpos[:] = q
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    soles = [m.site(f"sole_{s}").id for s in SIDES]
    mid = np.mean([d.site_xpos[s] for s in soles], axis=0)
    com = d.subtree_com[m.body("torso").id]
    R = d.site_xmat[soles[0]].reshape(3, 3)
    return np.array([com[0] - mid[0], R[2, 0], d.qpos[2] - mid[2]]), q


def balanced_qpos(m) -> tuple[np.ndarray, np.ndarray, float]:
    """(qpos, joint offsets, CoM - sole offset before) of the balanced stand."""
    d = mujoco.MjData(m)
    q0 = nominal_qpos(m)
    r0, _ = _residual(m, d, q0, np.zeros(3))
    target = np.array([0.0, r0[1], r0[2]])  # the nominal's sole pitch and height kept
    x = np.zeros(3)
    for _ in range(20):
        r, _ = _residual(m, d, q0, x)
        e = r - target
        if np.max(np.abs(e)) < 1e-6:
            break
        J = np.stack([(_residual(m, d, q0, x + h)[0] - r) / 1e-6 for h in np.eye(3) * 1e-6], axis=1)
        x -= np.linalg.lstsq(J, e, rcond=None)[0]
    return _residual(m, d, q0, x)[1], x, float(r0[0])


def run(label: str, patched: bool):
    orig = world3d.SpatialWorld.stand
    if patched:
        def stand(self):
            mujoco.mj_resetData(self.m, self.d)
            self.set_slope(self.alpha)
            self.d.qpos[:] = balanced_qpos(self.m)[0]
            mujoco.mj_kinematics(self.m, self.d)
            self.d.qpos[2] -= min(self.d.site_xpos[s][2] for s in self.sole)
            mujoco.mj_forward(self.m, self.d)
        world3d.SpatialWorld.stand = stand
    try:
        env = envs.make_env("digit", num_worlds=5, speed_profile=SWEEP, slope_range_deg=(0.0, 0.0),
                            episode_steps=300)
        w = env.worlds[0]
        env.set_seed(900_001)
        env.reset()
        mid = 0.5 * (w.sole_pos(0) + w.sole_pos(1))
        print(f"{label}: CoM - sole midpoint at reset {w.com()[0] - mid[0]:+.3f} m (x)")
        logs = rollout(env, alip_planner_for(env), 300, seed=900_001, stop_on_done=False)
    finally:
        world3d.SpatialWorld.stand = orig
    term = logs["terminated"][..., 0]
    alive = (np.cumsum(term, 0) - term) == 0
    v = np.where(alive, logs["info/v_avg"][..., 0], np.nan)
    vc = logs["info/v_des"][:, 0, 0]
    t = np.arange(1, len(vc) + 1) * env.dt_hl
    e = v - vc[:, None]

    def rmse(mask):
        return float(np.sqrt(np.nanmean(e[mask] ** 2)))

    r = speed_response(vc, v, env.dt_hl)
    print(f"  falls {int(term.any(0).sum())} of 5; RMSE first 1.5 s {rmse(t <= 1.5):.3f}, after {rmse(t > 1.5):.3f}, "
          f"all {rmse(t > 0):.3f} m/s; v_avg at 0.6 s {np.nanmean(v[19]):+.2f} m/s; "
          f"lag {np.nanmedian(r['lag_s']):.2f} s, corr {np.nanmedian(r['corr']):.2f}, "
          f"rate up {np.nanmedian(r['rate_up']):.2f} / down {np.nanmedian(r['rate_down']):.2f} m/s per s")


if __name__ == "__main__":
    m = envs.make_core("digit", num_worlds=1).model
    _, x, before = balanced_qpos(m)
    print(f"nominal stand: CoM {before:+.3f} m ahead of the soles' midpoint; balanced: offsets "
          + ", ".join(f"{n} {v:+.4f} rad" for n, v in zip(JOINTS, x, strict=True)))
    run("nominal stand", patched=False)
    run("balanced stand", patched=True)
