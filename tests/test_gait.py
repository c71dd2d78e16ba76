import numpy as np

from tsl_rl.gait import Gait, GaitConfig, eval_poly, quintic, swing_z_bezier


def test_quintic_boundary_conditions():
    c = quintic(0.1, -0.5, 2.0, 0.3, 0.4, v1=-0.2)
    assert np.allclose(eval_poly(c, 0.0), (0.1, -0.5, 2.0))
    assert np.allclose(eval_poly(c, 0.4), (0.3, -0.2, 0.0), atol=1e-9)


def test_bezier_boundary_and_clearance():
    z0, zT, c = -0.70, -0.705, 0.06
    z, d1, d2, *_ = swing_z_bezier(0.0, z0, zT, c)
    assert np.isclose(z, z0) and np.isclose(d1, 0.0)
    z, d1, *_ = swing_z_bezier(1.0, z0, zT, c)
    assert np.isclose(z, zT) and np.isclose(d1, 0.0)
    z, *_ = swing_z_bezier(0.5, z0, zT, c)
    assert np.isclose(z, 0.5 * (z0 + zT) + c)
    # derivatives agree with finite differences
    h = 1e-6
    for tau in (0.2, 0.6, 0.9):
        zp, zm = swing_z_bezier(tau + h, z0, zT, c)[0], swing_z_bezier(tau - h, z0, zT, c)[0]
        assert np.isclose((zp - zm) / (2 * h), swing_z_bezier(tau, z0, zT, c)[1], atol=1e-5)


def _gait():
    g = Gait(GaitConfig(step_duration=0.4, swing_clearance=0.06, nominal_height=0.7))
    g.reset(0, (-0.1, -0.7), (-0.5, 0.0), 0.0, 0.7, 0.0, [0.0, 0.0, 0.0, 0.0])
    return g


def test_references_continuous_when_target_moves():
    g = _gait()
    prev = None
    targets = [0.15, 0.25, 0.05, 0.3, 0.2]
    for k in range(400):
        if k % 30 == 0:
            g.set_command([targets[(k // 30) % len(targets)], 0.0, 0.1, -0.03], base_velocity=0.5)
        y, yd, _ = g.advance(0.001)
        if prev is not None:
            # position moves at most |velocity| dt (plus a small acceleration term): no jumps
            assert np.all(np.abs(np.array(y) - prev[0]) <= np.abs(prev[1]) * 0.001 + 2e-4), k
        prev = (np.array(y), np.array(yd))


def test_swing_reaches_final_target_with_ground_speed():
    g = _gait()
    g.set_command([0.2, 0.0, 0.0, 0.0], base_velocity=0.5)
    for _ in range(400):
        y, yd, _ = g.advance(0.001)
    assert abs(y[2] - 0.2) < 1e-3 and abs(yd[2] + 0.5) < 2e-2
    assert abs(y[3] - (-0.7 - 0.005)) < 1e-3  # zT = -(H_nom + dh) - p_off on flat ground
