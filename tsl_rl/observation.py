"""The HL observation shared by every robot (seed paper, "Reduced-Order State Space").

    s = (x, y, L^x, L^y, e_vx, e_vy, v_x^d, v_y^d, alpha)                      shape (..., 9)

x, y [m]: base position relative to the stance contact point (world horizontal axes);
L^x, L^y [kg m^2/s]: angular momentum about the stance contact point (x: roll, y: pitch axis);
e_v = v_avg - v^d [m/s]: average base velocity error; v^d [m/s]: command; alpha [rad]: slope.
Planar robots hold zeros in the lateral entries (y, L^x, e_vy, v_y^d).
"""

import numpy as np

OBS_NAMES = ("x", "y", "Lx", "Ly", "e_vx", "e_vy", "vx_d", "vy_d", "alpha")
OBS_DIM = len(OBS_NAMES)
# the task-space HL action a: swing-foot landing x, y [m], torso pitch [rad], height offset [m]
ACTION_NAMES = ("p_sw_x", "p_sw_y", "pitch", "dh")


def walking_direction(alpha):
    """Unit vector(s) along the slope in the x-z plane, uphill toward +x: (cos a, 0, sin a)."""
    alpha = np.asarray(alpha, dtype=float)
    return np.stack([np.cos(alpha), np.zeros_like(alpha), np.sin(alpha)], axis=-1)


def average_velocity(p_now, p_past, elapsed, alpha):
    """Average base velocity (v_x along the slope, v_y lateral) [m/s] over `elapsed` [s].

    p_now, p_past: base positions (..., 3) [m]; a zero `elapsed` gives zero velocity.
    """
    delta = np.asarray(p_now, dtype=float) - np.asarray(p_past, dtype=float)
    elapsed = np.asarray(elapsed, dtype=float)
    safe = np.where(elapsed > 0, elapsed, 1.0)
    vx = np.sum(delta * walking_direction(alpha), axis=-1) / safe
    vy = delta[..., 1] / safe
    return np.where(elapsed > 0, vx, 0.0), np.where(elapsed > 0, vy, 0.0)


def alip_observation(base_rel, L, v_avg, v_des, alpha):
    """Assemble s (..., 9) from base_rel (..., 2) [x, y], L (..., 2) [L^x, L^y],
    v_avg (..., 2), v_des (..., 2) and alpha (...,)."""
    base_rel, L = np.asarray(base_rel, dtype=float), np.asarray(L, dtype=float)
    v_avg, v_des = np.asarray(v_avg, dtype=float), np.asarray(v_des, dtype=float)
    alpha = np.asarray(alpha, dtype=float)[..., None]
    return np.concatenate([base_rel, L, v_avg - v_des, v_des, alpha], axis=-1)
