import numpy as np

from tsl_rl.metrics import settled_mask, speed_rmse


def test_settled_mask_counts_steps_since_command_change():
    v = np.array([0.5, 0.5, 0.5, 1.0, 1.0, 1.0, 1.0])[:, None]
    assert settled_mask(v, 2)[:, 0].tolist() == [False, False, True, False, False, True, True]


def _logs(v_avg, v_des, term):
    """rollout-like logs of (T, N) forward and (T, N) lateral speeds: info/v_avg, info/v_des (T, N, 2)."""
    return {"info/v_avg": np.stack(v_avg, -1), "info/v_des": np.stack(v_des, -1), "terminated": term[..., None]}


def test_speed_rmse_stops_at_first_fall_and_skips_transients():
    T = 6
    v_des = np.repeat(np.array([0, 0, 0, 1, 1, 1], float)[:, None], 2, 1)  # command steps at t = 3
    err = np.zeros((T, 2))
    err[:, 0] = [0.1, 0.1, 0.1, 0.9, 0.1, 0.1]  # transient error right after the change
    err[:, 1] = [0.2, 0.2, 5.0, 5.0, 5.0, 5.0]  # world 1 falls at t = 2 (its last counted step)
    term = np.zeros((T, 2), dtype=bool)
    term[2, 1] = True
    logs = _logs((v_des + err, np.zeros((T, 2))), (v_des, np.zeros((T, 2))), term)
    assert np.allclose(speed_rmse(logs, settle_steps=1)[0], 0.1)
    assert np.isclose(speed_rmse(logs)[1], np.sqrt((0.04 + 0.04 + 25.0) / 3))


def test_speed_rmse_reads_the_env_info_not_the_observation():
    """The tracking error is the base-position window's speed against the command (info), whatever
    the observation holds: observation noise, or Digit's stance-mirrored lateral entries, change
    nothing; a lateral command reversal is a command change."""
    T = 40
    v_des_y = np.where(np.arange(T) < 20, 0.5, -0.5)[:, None]  # reverses at step 20
    logs = _logs((np.zeros((T, 1)), v_des_y + 0.2), (np.zeros((T, 1)), v_des_y), np.zeros((T, 1), dtype=bool))
    logs["observation"] = np.random.default_rng(0).normal(size=(T, 1, 9))  # noise only
    assert np.isclose(speed_rmse(logs, settle_steps=5, axis="y")[0], 0.2)
    assert np.isclose(speed_rmse(logs, axis="x")[0], 0.0)
    assert settled_mask(v_des_y, 5)[20:25, 0].tolist() == [False] * 5  # the reversal restarts the settle time


def test_push_at_phase_starts_at_the_phase_and_the_push_matters():
    import numpy as np  # noqa: PLC0415

    from envs import make_env  # noqa: PLC0415
    from tsl_rl.planners import alip_planner_for  # noqa: PLC0415
    from tsl_rl.rollout import PushAtPhase, rollout  # noqa: PLC0415

    env = make_env("rabbit", num_worlds=3, speed_range=(0.5, 0.5), speed_resample_prob=0.0, episode_steps=120)
    push = PushAtPhase(env, [0.0, 150.0, -150.0], 0.3, phase=0.5, after_s=1.0)
    logs = rollout(env, alip_planner_for(env), 120, seed=0, stop_on_done=False, on_step=push)
    assert np.all(push.start_s >= 1.0)
    k = np.round(push.start_s / env.dt_hl).astype(int)  # HL step at which each push started
    ph = logs["info/phase"][k - 1, np.arange(3), 0]  # the phase the trigger saw
    assert np.all((ph >= 0.5) & (ph < 0.5 + env.dt_hl / env.cfg.gait.step_duration + 1e-6)), ph
    end = k + int(round(0.3 / env.dt_hl)) + 2  # each world's HL step just after its push ended
    x = logs["info/base_pos"][end, np.arange(3), 0]
    assert x[1] > x[0] + 0.1 and x[2] < x[0] - 0.1  # forward push: further; backward push: less far


def test_gait_diagnostics_of_alip_walking():

    from envs import make_env  # noqa: PLC0415
    from tsl_rl.metrics import gait_diagnostics  # noqa: PLC0415
    from tsl_rl.planners import alip_planner_for  # noqa: PLC0415
    from tsl_rl.rollout import rollout  # noqa: PLC0415

    v = 0.5
    env = make_env("rabbit", num_worlds=2, speed_range=(v, v), speed_resample_prob=0.0)
    logs = rollout(env, alip_planner_for(env), 300, seed=0)
    for d in gait_diagnostics(logs, env.dt_hl, env.cfg.gait.step_duration, env.cfg.episode.ticks_per_step):
        assert d["touchdowns"] == logs["info/step_count"][-1, d["world"], 0]
        assert 0.3 < d["step_duration_mean_s"] < 0.45 and d["step_duration_std_s"] < 0.02
        # periodic gait: step length = speed x step duration
        assert abs(d["step_length_mean_m"] - v * d["step_duration_mean_s"]) < 0.03
        assert d["max_slip_m"] < 0.01 and d["non_foot_contact_ticks"] == 0
        assert 0 <= d["saturated_tick_fraction"] < 0.05 and d["speed_var_settled"] < 0.01


def test_headline_tracking_holds_with_half_the_physics_step():
    """The committed RABBIT policy on SWEEP: settled RMSE and falls at 0.5 ms ticks (60 per HL
    step) match those at 1 ms (30 per HL step)."""
    from pathlib import Path  # noqa: PLC0415

    import numpy as np  # noqa: PLC0415

    from envs import EnvFactory  # noqa: PLC0415
    from envs.scenarios import SWEEP  # noqa: PLC0415
    from tsl_rl.experiment import run_policy  # noqa: PLC0415
    from tsl_rl.metrics import speed_rmse  # noqa: PLC0415

    root = Path(__file__).resolve().parents[1]

    ck = root / "results/rabbit_ppo/checkpoint_iter525.pt"
    out = {}
    for dt, ticks in ((0.001, 30), (0.0005, 60)):
        logs, env, _ = run_policy(ck, "rabbit", 2, 900_001, env_factory=EnvFactory, speed_profile=SWEEP,
                                  physics_dt=dt, ticks_per_step=ticks)
        assert abs(env.dt_hl - 0.03) < 1e-12
        term = logs["terminated"][..., 0]
        out[dt] = (int(term.any(0).sum()), float(np.nanmax(speed_rmse(logs, 25))))
    assert out[0.001][0] == out[0.0005][0] == 0
    assert out[0.0005][1] < 0.15 and abs(out[0.0005][1] - out[0.001][1]) < 0.03, out


def test_mean_ci95_brackets_the_mean():
    import numpy as np  # noqa: PLC0415

    from tsl_rl.metrics import mean_ci95  # noqa: PLC0415

    x = np.random.default_rng(1).normal(2.0, 0.5, size=200)
    m, lo, hi = mean_ci95(x)
    assert lo < m < hi and lo < 2.0 < hi and hi - lo < 0.25  # ~ 4 x 0.5 / sqrt(200) = 0.14
    assert np.isnan(mean_ci95([1.0])[1]) and mean_ci95([1.0, np.nan, 3.0])[0] == 2.0


def test_stop_when_all_fell_leaves_the_episode_table_unchanged():
    """Big pushes topple every world; ending the rollout once all have fallen gives the same rows."""
    from envs import make_env  # noqa: PLC0415
    from tsl_rl.planners import alip_planner_for  # noqa: PLC0415
    from tsl_rl.rollout import PushAtPhase, rollout  # noqa: PLC0415
    from tsl_rl.tables import episode_table  # noqa: PLC0415

    tables, lengths = [], []
    for stop in (False, True):
        env = make_env("rabbit", num_worlds=2, speed_range=(0.5, 0.5), speed_resample_prob=0.0, episode_steps=150)
        push = PushAtPhase(env, [600.0, -600.0], 0.5, phase=0.0, after_s=0.5)
        logs = rollout(env, alip_planner_for(env), 150, seed=0, stop_on_done=False, on_step=push,
                       stop_when_all_fell=stop)
        lengths.append(len(logs["reward"]))
        tables.append(episode_table(logs, env.dt_hl, 10, {"case": 0}))
    assert all(r["fell"] for r in tables[0]) and lengths[1] < lengths[0] == 150
    assert tables[0] == tables[1]


def _square_cell(x: float, fail_on: float | None = None) -> list[dict]:
    if x == fail_on:
        raise RuntimeError(f"cell {x} interrupted")
    return [{"x": x, "y": x * x / 3.0, "nan": float("nan")}]


def test_run_cells_is_independent_of_workers_and_resumes_from_its_cache(tmp_path):
    import json  # noqa: PLC0415

    import pytest  # noqa: PLC0415

    from tsl_rl.cells import run_cells  # noqa: PLC0415

    cells = [{"x": float(x)} for x in range(4)]
    serial = run_cells(_square_cell, cells)
    assert [r[0]["y"] for r in serial] == [x * x / 3.0 for x in range(4)]
    assert json.dumps(run_cells(_square_cell, cells, workers=2)) == json.dumps(serial)
    cache = tmp_path / "progress.jsonl"
    broken = [{**c, "fail_on": 2.0} for c in cells]
    with pytest.raises(RuntimeError, match="cell 2.0 interrupted"):
        run_cells(_square_cell, broken, cache=cache, key={"grid": 1})
    assert len(cache.read_text().splitlines()) == 3  # the key and the two cells done before the failure
    seen = []
    resumed = run_cells(_square_cell, [{**c, "fail_on": None} if c["x"] == 2.0 else c for c in broken], cache=cache,
                        key={"grid": 1}, on_done=lambda i, c, r: seen.append(i))
    assert seen == [2, 3] and json.dumps(resumed) == json.dumps(serial)
    with pytest.raises(ValueError, match="other settings"):
        run_cells(_square_cell, cells, cache=cache, key={"grid": 2})


def test_speed_response_finds_the_delay_and_the_rates(tmp_path):
    """A speed that follows a step command 1.2 s late through a 0.4 s ramp: lag 1.2 s (+ half the
    ramp), correlation near 1, rates 1 / 0.4 m/s per s; a fallen world (NaN) keeps its rows before
    the fall; the recipe reads evaluate_policy.py's CSV layout and writes one row per world."""
    import pytest  # noqa: PLC0415
    import speed_response as sr  # noqa: PLC0415

    from tsl_rl.metrics import speed_response  # noqa: PLC0415

    dt, T = 0.03, 400
    t = np.arange(1, T + 1) * dt
    v_cmd = np.where((t > 3) & (t < 7), 1.0, 0.0)
    ramp = np.clip((t - 3 - 1.2) / 0.4, 0, 1) - np.clip((t - 7 - 1.2) / 0.4, 0, 1)
    v = np.stack([ramp, np.where(t < 9, ramp, np.nan)], -1)
    r = speed_response(v_cmd, v, dt)
    assert np.allclose(r["lag_s"], 1.2 + 0.2, atol=0.04) and np.all(r["corr"] > 0.95)
    assert np.allclose(r["rate_up"], 2.5, rtol=0.05) and np.allclose(r["rate_down"], 2.5, rtol=0.05)
    with pytest.raises(ValueError, match="same T"):
        speed_response(v_cmd[:-1], v, dt)
    path = tmp_path / "e.csv"
    lines = ["t_s,v_cmd,v_avg_0,v_avg_1,p_sw_x"] + [
        f"{a:.5f},{c:.5f},{x:.5f},{'' if np.isnan(y) else f'{y:.5f}'},0.0"
        for a, c, x, y in zip(t, v_cmd, *v.T, strict=True)]
    path.write_text("\n".join(lines) + "\n")
    rows = sr.main(sr.Config(csvs=(path,), out=tmp_path / "r.csv"))
    assert [r["column"] for r in rows] == ["v_avg_0", "v_avg_1"] and abs(rows[0]["lag_s"] - 1.4) < 0.05
    (tmp_path / "f.csv").write_text("\n".join(line.rsplit(",", 1)[0].replace("v_avg_0", "R-FL-high")
                                               .replace("v_avg_1", "R-FL-low") for line in lines) + "\n")
    rows = sr.main(sr.Config(csvs=(tmp_path / "f.csv",), out=tmp_path / "r2.csv"))  # fig_speed_tracking layout
    assert [r["column"] for r in rows] == ["R-FL-high", "R-FL-low"] and abs(rows[1]["lag_s"] - 1.4) < 0.05
    with pytest.raises(ValueError, match="no such CSV"):
        sr.Config(csvs=(tmp_path / "nope.csv",))
