"""Domain randomization (envs/randomization.py): off = nominal, on = per-world dynamics, logged."""

import numpy as np
import pytest

from envs import make_env
from envs.randomization import RandomizationConfig
from tsl_rl.planners import alip_planner_for
from tsl_rl.rollout import rollout

DR = RandomizationConfig(enabled=True, obs_noise_std=(0.005,))


def test_each_world_gets_its_own_logged_dynamics():
    env = make_env("rabbit", num_worlds=3, randomization=DR, speed_range=(0.5, 0.5), speed_resample_prob=0.0)
    env.set_seed(0)
    td = env.reset()
    masses = [w.m.body_mass.sum() for w in env.worlds]
    assert len(set(np.round(masses, 6))) == 3 and all(w.m is not env.model for w in env.worlds)
    scale = td["info", "dr_mass_scale"].view(-1).numpy()
    assert np.allclose(scale, np.array(masses) / env.model.body_mass[1:].sum(), atol=1e-5)
    assert not np.allclose(td["info", "dr_friction"].numpy(), 1.0)
    nominal_gear = env.model.actuator_gear[:, 0]
    assert not np.allclose(env.worlds[0].m.actuator_gear[:, 0], nominal_gear)
    assert np.allclose(env.model.actuator_gear[:, 0], 1.0)  # the nominal model is untouched
    # the ALIP planner still walks the randomized robots (an easy command)
    logs = rollout(env, alip_planner_for(env), 150, seed=0)
    assert not logs["terminated"].any()


def test_randomization_is_seeded_and_off_by_default():
    def draws(seed):
        env = make_env("walker2d", num_worlds=2, randomization=DR)
        env.set_seed(seed)
        env.reset()
        return np.concatenate([w.m.body_mass for w in env.worlds])

    assert np.array_equal(draws(4), draws(4)) and not np.array_equal(draws(4), draws(5))
    env = make_env("walker2d", num_worlds=2)
    td = env.reset()
    assert all(w.m is env.model for w in env.worlds) and np.all(td["info", "dr_mass_scale"].numpy() == 1.0)


def test_delay_needs_a_python_low_level_and_delays_torques():
    delayed = RandomizationConfig(enabled=True, delay_ticks=(3, 3), mass_scale=(1.0, 1.0), com_offset=0.0,
                                  damping_scale=(1.0, 1.0), friction_scale=(1.0, 1.0), torque_scale=(1.0, 1.0))
    with pytest.raises(ValueError, match="delay_ticks > 0 needs a Python low level"):
        make_env("rabbit", randomization=delayed)
    env = make_env("rabbit", num_worlds=1, randomization=delayed, low_level="reference")
    applied = []
    w = env.worlds[0]
    step = w.step
    w.step = lambda u: (applied.append(np.array(u)), step(u))
    commanded = []
    ctl = env.controller

    class Record:
        def __getattr__(self, name):  # last_fallback, reset
            return getattr(ctl, name)

        def control(self, *a):
            out = ctl.control(*a)
            commanded.append(out[0].copy())
            return out

    env.controller = Record()
    td = env.reset()
    env.step(alip_planner_for(env)(td))
    assert np.all(applied[0] == 0) and np.allclose(applied[3], commanded[0])
    with pytest.raises(ValueError, match="mass_scale"):
        RandomizationConfig(mass_scale=(1.2, 1.0))


@pytest.mark.parametrize("low_level", ["compiled", "python"])
def test_digit_worlds_draw_their_own_dynamics_and_still_walk(low_level):
    """SpatialEnv under randomization: per-world model copies redrawn at reset (logged as
    info/dr_*), torques delayed by the drawn ticks; the nominal-model TSID under the 3D ALIP
    planner walks 3 s on every draw. Off by default: the shared nominal model, draws of 1."""
    dr = RandomizationConfig(enabled=True, delay_ticks=(2, 2), obs_noise_std=(0.005,))
    env = make_env("digit", num_worlds=2, speed_profile=((0.0, 0.5, 0.0),), slope_range_deg=(0.0, 0.0),
                   randomization=dr, low_level=low_level)
    env.set_seed(0)
    td = env.reset()
    nominal = float(env.model.body_subtreemass[env.worlds[0].base_body])
    masses = [float(w.m.body_subtreemass[w.base_body]) for w in env.worlds]
    assert all(w.m is not env.model for w in env.worlds) and masses[0] != masses[1]
    assert all(0.85 * nominal <= m <= 1.15 * nominal for m in masses)
    assert np.allclose(td["info", "dr_mass_scale"][:, 0].numpy(), np.array(masses) / nominal, atol=1e-4)
    assert list(env.delay) == [2, 2]
    logs = rollout(env, alip_planner_for(env), 100, seed=0)
    assert not logs["terminated"].any()
    if low_level == "compiled":  # two ticks of torques in flight (the C++ queue of each world)
        assert all(st.q_len == 2 for st in env._ft_state)
    else:
        assert all(len(q) == 2 for q in env.torque_queue)
    plain = make_env("digit", num_worlds=1)
    plain.set_seed(0)
    td = plain.reset()
    assert plain.worlds[0].m is plain.model and td["info", "dr_mass_scale"].item() == 1.0
