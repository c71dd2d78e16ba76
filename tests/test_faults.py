"""Faults and bad input: simulator divergence, controller failure, fuzzed env steps, config."""

import numpy as np
import pytest
import torch

from envs import ALL_ENVS, make_config, make_env
from envs.core import max_slope_deg
from tsl_rl.control.idqp import IDQPConfig
from tsl_rl.planners import alip_planner_for


@pytest.mark.fault(
    "sim_divergence",
    fault=("simulator divergence: non-finite `qpos`/`qvel`/`qacc`, or a MuJoCo warning (bad qpos/qvel/qacc, "
           "after which MuJoCo itself resets the data; contact or constraint buffer full)"),
    behaviour=("the world's episode ends as **truncated** (not terminated: it is no fall), its observation and "
               "reward terms are zeroed (finite), the collector resets it; the other worlds walk on"),
    counter=("`info/sim_failure` per HL step, `TaskSpaceEnv.sim_failures` over the env's life, "
             "`faults/sim_failure` per training iteration"),
    note="fast, reference and ID-QP low levels; NaN and 1e30 velocities injected mid-episode",
)
@pytest.mark.fault(
    "fl_singular",
    fault="FL KKT singular (e.g. non-finite state)",
    behaviour="zero torque",
    counter="`info/ll_fallback`",
    note="the reference path's KKT solve on the non-finite state",
)
@pytest.mark.parametrize("low_level", ["fast", "reference", "idqp"])
def test_divergence_truncates_flags_counts_and_resets(low_level):
    env = make_env("rabbit", num_worlds=3, low_level=low_level)
    td, planner = env.reset(), alip_planner_for(env)
    seen = []
    for k in range(16):
        if k == 8:
            env.worlds[1].d.qvel[:] = np.nan  # NaN state
        if k == 11:
            env.worlds[2].d.qvel[:] = 1e30  # blow-up: MuJoCo warns and resets the data
        out, td = env.step_and_maybe_reset(planner(td))
        nxt = out["next"]
        fail = nxt["info", "sim_failure"].view(-1).bool()
        if fail.any():
            seen.append((k, fail.nonzero().view(-1).tolist()))
            assert torch.equal(nxt["truncated"].view(-1), fail | nxt["truncated"].view(-1))
            assert not nxt["terminated"].view(-1)[fail].any()  # no fall
            assert nxt["reward"].view(-1)[fail].eq(0).all()
        assert torch.isfinite(nxt["observation"]).all() and torch.isfinite(nxt["reward"]).all()
    assert seen == [(8, [1]), (11, [2])]
    assert env.sim_failures == 2
    ep = td["info", "episode_step"].view(-1).tolist()
    assert ep == [16, 16 - 9, 16 - 12]  # the failed worlds were reset and walk on


@pytest.mark.fault(
    "idqp_failure",
    fault="ID-QP solve fails or is infeasible",
    behaviour=("FL's torques (same KKT system, least squares) clipped to the limits; zero torque if even that "
               "fails"),
    counter=("`info/ll_fallback` (ticks in the HL step), `info/ll_fallback_episode`, `faults/ll_fallback` per "
             "iteration"),
)
def test_controller_failure_is_counted_per_episode():
    env = make_env("rabbit", num_worlds=2, low_level="idqp", idqp=IDQPConfig(f_min=1e5))
    td, planner = env.reset(), alip_planner_for(env)
    for _ in range(5):
        td = env.step(planner(td))["next"]
    ticks = 5 * env.cfg.episode.ticks_per_step
    assert td["info", "ll_fallback"].view(-1).tolist() == [env.cfg.episode.ticks_per_step] * 2
    assert td["info", "ll_fallback_episode"].view(-1).tolist() == [ticks] * 2


def _fuzz(name: str, worlds: int, steps: int, low_level: str, seed: int, inject_prob: float = 0.005) -> dict:
    """The combined stress: random actions with entries at +-1e9, NaN / inf actions, commands up to
    +-50 m/s, slopes up to the robot's validated limit (envs.core.max_slope_deg), pushes up to
    10 kN, injected divergences."""
    cfg0 = make_config(name)
    ll = {"low_level": low_level} if hasattr(cfg0, "low_level") else {}  # joint-PD envs: none
    limit = max_slope_deg(cfg0.robot)
    lateral = {"speed_range_y": (-50.0, 50.0)} if hasattr(cfg0, "speed_range_y") else {}
    env = make_env(name, num_worlds=worlds, speed_range=(-50.0, 50.0), speed_resample_prob=0.2,
                   slope_range_deg=(-limit, limit), episode_steps=120, **lateral, **ll)
    rng = np.random.default_rng(seed)
    env.set_seed(seed)
    td = env.reset()
    low, high = env.action_spec.space.low[0].numpy(), env.action_spec.space.high[0].numpy()
    na = len(low)
    n = {"steps": 0, "nan_rejected": 0, "clipped": 0, "clipped_expected": 0, "injected": 0, "sim_failure": 0,
         "done": 0, "pushes": 0}
    for _ in range(steps):
        a = rng.normal(size=(worlds, na)) * (high - low) + (high + low) / 2
        a[rng.random((worlds, na)) < 0.05] = 1e9 * rng.choice([-1, 1])
        if rng.random() < 0.03:  # a NaN/inf action: one clear error, nothing stepped
            bad = a.copy()
            bad[rng.integers(worlds), rng.integers(na)] = rng.choice([np.nan, np.inf])
            td["action"] = torch.as_tensor(bad, dtype=torch.float32)
            with pytest.raises(ValueError, match="'action'"):
                env.step(td)
            n["nan_rejected"] += 1
        for i in np.flatnonzero(rng.random(worlds) < 0.02):
            w = env.worlds[i]
            w.set_push(rng.uniform(-10_000, 10_000, 3) * np.array([1, 0, 1]), w.d.time, rng.uniform(0.05, 1.0))
            n["pushes"] += 1
        inject = rng.random(worlds) < inject_prob
        for i in np.flatnonzero(inject):
            env.worlds[i].d.qvel[:] = rng.choice([np.nan, 1e30])
        a32 = torch.as_tensor(a, dtype=torch.float32)
        td["action"] = a32
        out, td = env.step_and_maybe_reset(td)
        nxt = out["next"]
        assert torch.isfinite(nxt["observation"]).all() and torch.isfinite(nxt["reward"]).all()
        fail = nxt["info", "sim_failure"].view(-1).numpy().astype(bool)
        assert fail[inject].all()  # every injected divergence is flagged
        n["injected"] += int(inject.sum())
        n["sim_failure"] += int(fail.sum())
        n["clipped"] += int(nxt["info", "clipped"].sum())
        a_f = a32.numpy()
        n["clipped_expected"] += int(np.sum((a_f < low - 1e-7) | (a_f > high + 1e-7)))
        n["done"] += int(nxt["done"].sum())
        n["steps"] += worlds
    assert env.sim_failures == n["sim_failure"]
    return n


@pytest.mark.fault(
    "nonfinite_action",
    fault="NaN / inf action",
    behaviour=("`ValueError: TaskSpaceEnv: key 'action' holds NaN or inf in worlds [...]`; nothing is stepped. "
               'Chosen over "end the episode and count it": a policy that emits NaN is a bug to stop on, and '
               "PPO would otherwise learn from garbage"),
    counter="the exception",
    note="on ~3 % of steps, every registered env",
)
@pytest.mark.fault(
    "out_of_bound_action",
    fault="finite out-of-bound action (up to 1e9)",
    behaviour="clipped to the robot's bounds",
    counter="`info/clipped` (entries), logged per iteration",
    note="asserts the counter equals the number of out-of-bound entries",
)
@pytest.mark.parametrize("name", ALL_ENVS)
def test_fuzz_registered_env(name):
    if name == "digit":  # the compiled TSID (30 QPs per world step): fewer worlds, denser faults
        n = _fuzz(name, worlds=4, steps=250, low_level="compiled", seed=len(name), inject_prob=0.01)
        assert n["steps"] == 1000
    else:
        n = _fuzz(name, worlds=16, steps=220, low_level="fast", seed=len(name))
        assert n["steps"] >= 3500  # 5 planar envs: > 17,000 world steps in all
    assert n["clipped"] == n["clipped_expected"] > 0
    assert n["nan_rejected"] > 0 and n["injected"] > 0 and n["pushes"] > 0
    assert n["sim_failure"] >= n["injected"]
    assert n["done"] > 0


@pytest.mark.slow
@pytest.mark.parametrize("name", ALL_ENVS)
def test_fuzz_registered_env_10k_world_steps(name):
    """The slow suite's fuzz: >= 10,000 world steps per env class under the combined stress."""
    worlds = 8 if name == "digit" else 32
    n = _fuzz(name, worlds=worlds, steps=10_000 // worlds + 1, low_level="compiled" if name == "digit" else "fast",
              seed=100 + len(name), inject_prob=0.005)
    assert n["steps"] >= 10_000
    assert n["clipped"] == n["clipped_expected"] > 0 and n["sim_failure"] >= n["injected"] > 0


def test_fuzz_digit_python_tsid():
    n = _fuzz("digit", worlds=4, steps=60, low_level="python", seed=5, inject_prob=0.03)
    assert n["clipped"] == n["clipped_expected"] > 0 and n["steps"] == 240
    assert n["injected"] > 0 and n["sim_failure"] >= n["injected"]


def test_fuzz_idqp():
    n = _fuzz("walker2d", worlds=4, steps=60, low_level="idqp", seed=7)
    assert n["clipped"] == n["clipped_expected"] and n["steps"] == 240


@pytest.mark.parametrize("overrides,match", [
    (dict(speed_range=()), "speed_range"),
    (dict(speed_range=(1.0, -1.0)), "speed_range"),
    (dict(slope_range_deg=(0.0, float("nan"))), "slope_range_deg"),
    (dict(low_level="qp"), "low_level must be one of"),
    (dict(num_worlds=0), "num_worlds"),
    (dict(episode_steps=0), "episode_steps"),
    (dict(speed_reward_scale=0.0), "speed_reward_scale"),
    (dict(speed_resample_prob=2.0), "speed_resample_prob"),
    (dict(not_a_key=1), "unknown TaskSpaceConfig keys"),
])
@pytest.mark.fault(
    "bad_config",
    fault="bad configuration",
    behaviour=("`ValueError` before any work starts, naming the value and the valid choices (unknown "
               "env/robot/low level/collector backend/profile, unknown config keys, empty or reversed "
               "speed/slope ranges, non-positive step duration, worlds, episode length, reward width, resample "
               "probability outside [0, 1], ...)"),
    counter="the exception",
    note="9 cases",
)
def test_bad_env_config_rejected(overrides, match):
    with pytest.raises(ValueError, match=match):
        make_config("rabbit", **overrides)


@pytest.mark.parametrize("name,slope", [("rabbit", 1000.0), ("walker2d", 34.0), ("walker2d_e2e", -30.0),
                                        ("digit", 55.0), ("digit_e2e", 90.0)])
@pytest.mark.fault(
    "slope_beyond_reset",
    fault=("slopes beyond what a robot's envs reset on (e.g. 1000 deg; walker2d from ~34 deg, Digit from "
           "~55 deg)"),
    behaviour=("`ValueError` naming the range and the robot's limit at config time (rabbit 50, walker2d 25, "
               "digit 50 deg: the measured reset limits, each robot's constants' `max_slope_deg`, less 5 deg); "
               "before: a reset failure that did not name the slope, or zero observations"),
)
def test_slopes_beyond_what_reset_handles_are_named(name, slope):
    with pytest.raises(ValueError, match=r"slope_range_deg .* is outside \[-\d+, \d+\] deg"):
        make_config(name, slope_range_deg=(0.0, slope) if slope > 0 else (slope, 0.0))


@pytest.mark.fault("bad_config")
def test_unknown_env_robot_and_gait_rejected():
    import dataclasses  # noqa: PLC0415

    with pytest.raises(ValueError, match="unknown env 'digit2'; expected one of"):
        make_env("digit2")
    from envs.robots import get_robot  # noqa: PLC0415

    with pytest.raises(ValueError, match="unknown robot 'hopper'"):
        get_robot("hopper")
    gait = make_config("rabbit").gait
    with pytest.raises(ValueError, match="step_duration must be > 0"):
        dataclasses.replace(gait, step_duration=-0.4)


@pytest.mark.fault(
    "missing_or_complex_action",
    fault="step without an `action` key, or with a complex-valued action",
    behaviour=("`KeyError` naming the missing key and the expected shape / `ValueError` naming the dtype "
               "(before: AttributeError on `None.detach`; the imaginary part silently dropped)"),
    note="every registered env",
)
@pytest.mark.parametrize("name", ALL_ENVS)
def test_missing_or_complex_action_is_a_clear_error(name):
    env = make_env(name, num_worlds=2)
    td = env.reset()
    with pytest.raises(KeyError, match="no 'action' key"):
        env.step(td.exclude("action"))
    td["action"] = torch.zeros(env.action_spec.shape, dtype=torch.complex64)
    with pytest.raises(ValueError, match="complex"):
        env.step(td)


@pytest.mark.parametrize("name", ALL_ENVS)
def test_bad_speed_ramp_config_is_named(name):
    with pytest.raises(ValueError, match="speed_ramp_prob"):
        make_config(name, speed_ramp_prob=1.5)
    with pytest.raises(ValueError, match="speed_ramp_s"):
        make_config(name, speed_ramp_s=(2.0, 1.0))


def test_speed_commands_change_by_steps_and_linear_ramps():
    """speed_ramp_prob: a resampled command is reached by a linear ramp of speed_ramp_s seconds;
    with 0 (the default) every change is a step, as before."""
    def commands(**kw):
        env = make_env("rabbit", num_worlds=2, speed_resample_prob=0.05, episode_steps=400, **kw)
        env.set_seed(3)
        td = env.reset()
        v = []
        for _ in range(300):
            td["action"] = env.action_spec.zero()
            td = env.step(td)["next"]
            v.append(td["observation"][:, 6].numpy().copy())
        return np.array(v)

    v = commands()
    n_steps = int((np.abs(np.diff(v, axis=0)) > 1e-6).sum())  # changes: resamples and resets
    v = commands(speed_ramp_prob=1.0, speed_ramp_s=(1.0, 1.0))
    inc = np.diff(v[:, 0])
    n_ramp = int((np.abs(np.diff(v, axis=0)) > 1e-6).sum())
    assert n_ramp > 5 * n_steps  # each 1 s ramp moves the command on ~33 HL steps
    # a ramp's increments are equal (linear) for its ~33 steps
    runs, k = [], 0
    for a, b in zip(inc[:-1], inc[1:], strict=True):
        k = k + 1 if abs(a) > 1e-6 and abs(a - b) < 1e-5 else 0
        runs.append(k)
    assert max(runs) >= 25
