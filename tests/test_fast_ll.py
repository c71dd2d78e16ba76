"""The C low level (default) against the pure-Python reference: same torques, same rollouts."""

import numpy as np
import pytest
import torch

from envs import make_env
from tsl_rl.control.fast import FastLowLevel
from tsl_rl.planners import alip_planner_for
from tsl_rl.rollout import rollout


@pytest.mark.parametrize("robot", ["rabbit", "walker2d"])
def test_same_torques_on_recorded_states(robot):
    env = make_env(robot, num_worlds=1, low_level="reference", speed_range=(0.4, 0.4), speed_resample_prob=0.0)
    fast = FastLowLevel(env.model, env.task, env.cfg.gait, env.cfg.fl, env.worlds[0].floor_geom,
                        env.worlds[0].foot_geom)
    td = env.reset()
    planner = alip_planner_for(env)
    w, g = env.worlds[0], env.gaits[0]
    checked = 0
    for _ in range(40):  # visit single-support states of several steps
        td = env.step(planner(td))["next"]
        state = FastLowLevel.state_from_gait(g, w.normal, env.stance_start[0])
        y, yd, ydd = g.advance(0.0)
        u_ref, sat_ref = env.controller(w.d, g.stance, w.normal, y, yd, ydd)
        raw_ref = env.controller.last_raw.copy()
        u_fast, raw_fast, sat_fast = fast.torque(w.d, state, y, yd, ydd)
        assert np.allclose(raw_fast, raw_ref, rtol=0, atol=1e-9), np.abs(raw_fast - raw_ref).max()
        assert np.allclose(u_fast, u_ref, atol=1e-9) and sat_fast == sat_ref
        checked += 1
    assert checked == 40


@pytest.mark.parametrize("robot", ["rabbit", "walker2d"])
def test_same_rollout(robot):
    def run(low_level):
        torch.manual_seed(0)
        env = make_env(robot, num_worlds=2, low_level=low_level, speed_range=(-0.5, 0.5))
        return rollout(env, alip_planner_for(env), 60, seed=3)

    ref, fast = run("reference"), run("fast")
    for key in ("observation", "action", "info/base_pos", "info/step_count", "info/L_touchdown", "info/slip"):
        assert np.allclose(ref[key], fast[key], atol=1e-5), (key, np.abs(ref[key] - fast[key]).max())
    assert ref["info/step_count"][-1].min() >= 3  # several touchdowns were compared
