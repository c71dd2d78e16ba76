"""Walking-core acceptance: ALIP planner + FL walks 9 s on flat ground (5 initial states each)."""

import numpy as np
import pytest

from envs import make_env
from tsl_rl.metrics import speed_tracking
from tsl_rl.planners import alip_planner_for
from tsl_rl.rollout import rollout

SLIP_LIMIT = 0.010  # m per stance
CASES = [("rabbit", v) for v in (-0.5, 0.0, 0.25, 0.5, 1.0)] + [("walker2d", v) for v in (-0.5, 0.0, 0.25, 0.5)]


@pytest.mark.parametrize("robot,speed", CASES)
def test_alip_planner_walks(robot, speed):
    env = make_env(robot, num_worlds=5, speed_range=(speed, speed), speed_resample_prob=0.0)
    logs = rollout(env, alip_planner_for(env), 300, seed=0)
    assert len(logs["done"]) == 300, "an episode ended early"
    assert not logs["terminated"].any()
    assert np.all(logs["info/step_count"][-1] >= 15)
    assert logs["info/non_foot_contact"].sum() == 0, "a non-foot geom touched the ground"
    assert np.all(logs["info/slip"][-1] < SLIP_LIMIT)
    # v_avg recomputed here from base positions over a window of T, last 5 s
    err = speed_tracking(logs, env.dt_hl, env.window, 0.0, speed)["mean_abs_err"]
    assert np.all(err < 0.05), err
