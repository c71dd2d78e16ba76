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


@pytest.mark.parametrize("robot", ["rabbit", "walker2d"])
def test_height_follows_slope_in_c_as_in_python_and_walks_down_and_up(robot):
    """GaitConfig.height_follows_slope on the planar robots: the C HL step follows the Python loop
    on a -10 deg slope, and with it the ALIP planner walks Rabbit at 0.5 m/s down -10 deg and
    backward (downhill) on +10 deg, where the base held above the stance contact falls."""
    def run(low_level, slope, speed, follows, steps=60):
        torch.manual_seed(0)
        env = make_env(robot, num_worlds=2, low_level=low_level, speed_range=(speed, speed), speed_resample_prob=0.0,
                       slope_range_deg=(slope, slope), gait={"height_follows_slope": follows})
        return rollout(env, alip_planner_for(env), steps, seed=3)

    ref, fast = run("reference", -10.0, 0.5, True), run("fast", -10.0, 0.5, True)
    for key in ("observation", "action", "info/base_pos", "info/step_count"):
        assert np.allclose(ref[key], fast[key], atol=1e-5), (key, np.abs(ref[key] - fast[key]).max())
    if robot == "rabbit":
        for slope, speed in ((-10.0, 0.5), (10.0, -0.5)):
            fell = {f: bool(run("fast", slope, speed, f, steps=200)["terminated"].any()) for f in (True, False)}
            assert fell == {True: False, False: True}, (slope, speed, fell)
