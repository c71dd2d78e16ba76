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


def test_the_alip_planner_comes_from_what_the_env_declares():
    """alip_planner_for reads env.alip_parameters() (no robot names, no world internals): a planar
    env gets the 2D planner with its model's mass, a 3D one the 3D planner; a joint-level env, or a
    declaration of another dimension, is a clear error."""
    import pytest  # noqa: PLC0415

    from envs import make_env  # noqa: PLC0415
    from tsl_rl.planners import ALIP3DPlanner, ALIPPlanner, alip3d_planner_for, alip_planner_for  # noqa: PLC0415

    env = make_env("walker2d", num_worlds=1)
    p = alip_planner_for(env, integral_gain=0.2)
    assert isinstance(p, ALIPPlanner) and p.cfg.integral_gain == 0.2
    assert p.cfg.mass == pytest.approx(float(env.model.body_subtreemass[env.task.torso_body]))
    assert (p.cfg.height, p.cfg.step_duration) == (env.cfg.gait.nominal_height, env.cfg.gait.step_duration)

    class Toy:  # any env that declares its ALIP parameters
        def __init__(self, dims):
            self.dims = dims

        def alip_parameters(self):
            return {"dims": self.dims, "mass": 10.0, "height": 0.5, "step_duration": 0.3,
                    "action_low": (-0.3, 0.0, -0.2, -0.1), "action_high": (0.3, 0.0, 0.2, 0.05)}

    assert isinstance(alip_planner_for(Toy(2)), ALIPPlanner)
    three = Toy(3)
    three.alip_parameters = lambda: {**Toy(3).alip_parameters(), "step_width": 0.2, "hl_period": 0.03}
    assert isinstance(alip_planner_for(three), ALIP3DPlanner) and isinstance(alip3d_planner_for(three), ALIP3DPlanner)
    with pytest.raises(ValueError, match="must be 2 or 3"):
        alip_planner_for(Toy(4))
    with pytest.raises(ValueError, match="3D task-space env"):
        alip3d_planner_for(Toy(2))
    with pytest.raises(TypeError, match="declares no alip_parameters"):
        alip_planner_for(make_env("rabbit_e2e", num_worlds=1))
