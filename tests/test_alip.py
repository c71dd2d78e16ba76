from scipy.integrate import solve_ivp

from tsl_rl import alip

M, H = 32.0, 0.64


def test_closed_form_matches_integration():
    A = alip.dynamics_matrix(M, H)
    for x0, L0, t in [(0.05, 3.0, 0.4), (-0.1, 12.0, 0.25), (0.0, -8.0, 0.37)]:
        sol = solve_ivp(lambda _, s: A @ s, (0, t), [x0, L0], rtol=1e-12, atol=1e-12)
        x, L = alip.propagate(x0, L0, t, M, H)
        assert abs(x - sol.y[0, -1]) < 1e-6
        assert abs(L - sol.y[1, -1]) < 1e-6


def test_foot_placement_reaches_desired_momentum():
    T, L_end, L_des = 0.4, 15.0, 11.0
    u = alip.foot_placement(L_end, L_des, T, M, H)
    # after touchdown the CoM is at -u relative to the new contact; L is continuous
    _, L_next = alip.propagate(-u, L_end, T, M, H)
    assert abs(L_next - L_des) < 1e-9


def test_periodic_gait_is_periodic_and_has_speed_v():
    T, v = 0.4, 0.7
    L0 = alip.periodic_L(v, T, M, H)
    s = v * T
    x1, L1 = alip.propagate(-s / 2, L0, T, M, H)
    assert abs(x1 - s / 2) < 1e-9 and abs(L1 - L0) < 1e-9
    # placing the next foot at u = s/2 ahead of the CoM repeats the step
    assert abs(alip.foot_placement(L1, L0, T, M, H) - s / 2) < 1e-9
