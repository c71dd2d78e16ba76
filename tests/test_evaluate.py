import numpy as np

from tsl_rl.evaluate import settled_mask, speed_rmse


def test_settled_mask_counts_steps_since_command_change():
    v = np.array([0.5, 0.5, 0.5, 1.0, 1.0, 1.0, 1.0])[:, None]
    assert settled_mask(v, 2)[:, 0].tolist() == [False, False, True, False, False, True, True]


def test_speed_rmse_stops_at_first_fall_and_skips_transients():
    T = 6
    obs = np.zeros((T, 2, 9))
    obs[:, :, 6] = np.array([0, 0, 0, 1, 1, 1])[:, None]  # command steps at t = 3
    obs[:, 0, 4] = [0.1, 0.1, 0.1, 0.9, 0.1, 0.1]  # transient error right after the change
    obs[:, 1, 4] = [0.2, 0.2, 5.0, 5.0, 5.0, 5.0]  # world 1 falls at t = 2 (its last counted step)
    term = np.zeros((T, 2), dtype=bool)
    term[2, 1] = True
    assert np.allclose(speed_rmse(obs, term, settle_steps=1)[0], 0.1)
    assert np.isclose(speed_rmse(obs, term)[1], np.sqrt((0.04 + 0.04 + 25.0) / 3))
