import dataclasses
import re
from pathlib import Path

import alip_walk
import numpy as np
import pytest


def test_alip_walk_smoke(tmp_path):
    summary = alip_walk.main(alip_walk.Config(robot="walker2d", speed=0.25, worlds=1, steps=20, out=tmp_path))
    assert summary["falls"] == 0 and summary["hl_steps"] == 20
    csv = (tmp_path / "alip_walk_walker2d_+0.25.csv").read_text().splitlines()
    assert csv[0].startswith("t_s,v_cmd") and len(csv) == 21
    assert (tmp_path / "alip_walk_walker2d_+0.25.png").stat().st_size > 1000


def test_alip_walk_digit_smoke(tmp_path):
    summary = alip_walk.main(alip_walk.Config(robot="digit", speed=0.3, speed_y=0.1, worlds=1, steps=20,
                                              out=tmp_path))
    assert summary["falls"] == 0 and summary["low_level"] == "tsid" and summary["touchdowns"][0] >= 1
    assert (tmp_path / "alip_walk_digit_+0.30_tsid_vy+0.10.png").stat().st_size > 1000
    with pytest.raises(ValueError, match="speed_y is for the 3D robot"):
        alip_walk.main(alip_walk.Config(robot="rabbit", speed_y=0.1, out=tmp_path))


def test_fig_alip_prediction_smoke(tmp_path):
    import fig_alip_prediction as fig  # noqa: PLC0415

    cfg = fig.Config(seconds=2.0, worlds=1, skip_steps=1, out=tmp_path, wandb=False)
    out = fig.main(cfg)
    summary = {(s["geometry"], s["controller"], s["perturbation"]): s for s in out["summary"]}
    assert set(summary) == set(fig.CELLS) | set(fig.extra_cells(cfg))
    assert [s["row"] for s in out["summary"]] == ["paper"] * 4 + ["extra"] * 4  # the paper's cells first, kept
    for s in summary.values():
        assert s["falls"] == 0 and s["steps"] >= 2
        # ALIP with the actual step time predicts the touchdown L^y within 5 % of m H * 1 m/s
        assert s["rmse_timed_mps"] < 0.05 and s["rmse_timed_mps"] <= s["rmse_mps"]
    delay = summary[("ideal", "FL", "delay 20 ms")]
    assert delay["low_level"] == "reference"  # the compiled FL has no torque queue
    # the perturbations change the walk: steps end at other times than in the ideal cell
    assert delay["step_duration_mean_s"] < summary[("ideal", "FL", "none")]["step_duration_mean_s"] - 0.005
    rows = (tmp_path / "alip_prediction.csv").read_text().splitlines()
    assert rows[0].startswith("geometry,controller,perturbation") and len(rows) > 16
    assert (tmp_path / "alip_prediction.png").stat().st_size > 1000


def test_fig_alip_prediction_rejects_bad_phase():
    import fig_alip_prediction as fig  # noqa: PLC0415
    import pytest  # noqa: PLC0415

    with pytest.raises(ValueError, match="predict_phase"):
        fig.Config(predict_phase=1.5)
    with pytest.raises(ValueError, match="leg_mass_scale"):
        fig.Config(leg_mass_scale=0.0)


def test_scale_leg_masses_keeps_the_torso():
    import fig_alip_prediction as fig  # noqa: PLC0415

    from envs import make_env  # noqa: PLC0415

    env = make_env("rabbit", num_worlds=2)
    m, torso = env.model, env.task.torso_body
    before, total = m.body_mass.copy(), float(m.body_subtreemass[torso])
    fig.scale_leg_masses(env, 1.5)
    legs = [b for b in range(m.nbody) if b != torso and before[b] > 0]
    assert m.body_mass[torso] == before[torso] and len(legs) == 4
    assert all(abs(m.body_mass[b] - 1.5 * before[b]) < 1e-12 for b in legs)
    assert abs(m.body_subtreemass[torso] - (total + 0.5 * sum(before[b] for b in legs))) < 1e-9


# the one committed policy the tests read (a trained Rabbit actor, 0.8 MB); other envs' checkpoints
# are untrained ones built by tests/conftest.py's actor_checkpoint fixture
RABBIT_CKPT = Path(__file__).resolve().parents[1] / "results/rabbit_ppo/checkpoint_iter525.pt"


def test_fig_speed_tracking_smoke(tmp_path, actor_checkpoint):
    import fig_speed_tracking as fig  # noqa: PLC0415
    import pytest  # noqa: PLC0415

    out = fig.main(fig.Config(checkpoints=(RABBIT_CKPT, actor_checkpoint("walker2d")), worlds=1, seconds=0.6,
                              out=tmp_path,
                              wandb=False, profiles=("AGGRESSIVE",)))
    labels = [r["label"] for r in out["table"]]
    assert labels == ["R-FL-high", "R-FL-low", "R-IDQP-high", "R-IDQP-low",
                      "W-FL-high", "W-FL-low", "W-IDQP-high", "W-IDQP-low"]
    assert all(np.isfinite(r["rmse_mps"]) for r in out["table"])
    header = (tmp_path / "speed_tracking_AGGRESSIVE.csv").read_text().splitlines()[0]
    assert header == "t_s,v_cmd," + ",".join(labels)
    assert (tmp_path / "speed_tracking_AGGRESSIVE.png").stat().st_size > 1000
    with pytest.raises(ValueError, match="unknown speed profile"):
        fig.Config(profiles=("ZIGZAG",))


def test_fig_speed_tracking_rejects_mismatched_robots():
    import fig_speed_tracking as fig  # noqa: PLC0415
    import pytest  # noqa: PLC0415

    with pytest.raises(ValueError, match="one robot per checkpoint"):
        fig.Config(checkpoints=(RABBIT_CKPT,), robots=("rabbit", "walker2d"))


def test_fig_policy_actions_smoke(tmp_path):
    import fig_policy_actions as fig  # noqa: PLC0415

    res = fig.main(fig.Config(checkpoint=RABBIT_CKPT, speeds=(0.5,), step_change=(0.3, 0.0, 0.5), seconds=0.6,
                              out=tmp_path, wandb=False))
    assert len(res) == 2
    for r in res.values():
        assert r["actions"].shape == (20, 4) and not r["fell"]
    assert r["v_cmd"][0] == 0.0 and r["v_cmd"][-1] == 0.5
    assert (tmp_path / "policy_actions_rabbit.png").stat().st_size > 1000


def test_fig_policy_actions_runs_flat_and_ends_a_fallen_trace(tmp_path):
    """Flat unless --slope-deg; a world that falls (a flat-trained Rabbit on -25 deg) is not
    reset, so its v_avg and actions after the fall step are NaN, in the CSV too."""
    import fig_policy_actions as fig  # noqa: PLC0415

    res = fig.main(fig.Config(checkpoint=RABBIT_CKPT, speeds=(1.0,), step_change=(0.3, 0.0, 0.5), seconds=3.0,
                              slope_deg=-25.0, out=tmp_path, wandb=False))
    r = res["v_d = +1.0"]
    assert r["fell"] and 0 < r["t_fall_s"] < 3.0 and r["slope_deg"] == pytest.approx(-25.0)
    lines = (tmp_path / "policy_actions_rabbit.csv").read_text().splitlines()
    head = lines[0].split(",")
    t_s, csv_v = (np.array([float(line.split(",")[head.index(c)]) for line in lines[1:]])
                  for c in ("t_s", "v_d = +1.0/v_avg"))
    k = int(np.argmin(np.abs(t_s - r["t_fall_s"]))) + 1  # the step after the fall step
    assert t_s[k - 1] == pytest.approx(r["t_fall_s"], abs=1e-4)
    for x in (r["v_avg"], r["actions"], csv_v):  # the fall step is the last walking data
        assert np.isfinite(x[:k]).all() and np.isnan(x[k:]).all()
    flat = fig.main(fig.Config(checkpoint=RABBIT_CKPT, speeds=(0.5,), step_change=(0.3, 0.0, 0.5), seconds=0.3,
                               out=tmp_path / "flat", wandb=False))
    assert all(x["slope_deg"] == 0.0 and not x["fell"] for x in flat.values())
    with pytest.raises(ValueError, match="slope_deg"):
        fig.Config(slope_deg=float("nan"))


def test_fig_slope_grid_smoke(tmp_path):
    import fig_slope_grid as fig  # noqa: PLC0415

    out = fig.main(fig.Config(checkpoint=RABBIT_CKPT, speeds=(0.5,), slopes=(0.0, 5.0), episodes=2, seconds=1.5,
                              settle_s=0.5, out=tmp_path, wandb=False))
    assert len(out["rows"]) == 4 and len(out["cells"]) == 2
    flat = [r for r in out["rows"] if r["slope_deg"] == 0.0]
    assert all(r["fell"] == 0 and r["rmse_vx"] < 0.3 and len(r["checkpoint_sha256"]) == 12 for r in flat)
    rows = (tmp_path / "slope_grid_rabbit.csv").read_text().splitlines()
    assert rows[0].startswith("robot,v_x_d,v_y_d,slope_deg,world,checkpoint") and len(rows) == 5
    assert (tmp_path / "slope_grid_rabbit.png").stat().st_size > 1000
    cfg = fig.Config(checkpoint=RABBIT_CKPT, speeds=(0.5,), slopes=(0.0, 5.0), episodes=2, seconds=1.5,
                     settle_s=0.5, out=tmp_path, wandb=False, replot=True)
    again = fig.main(cfg)  # redrawn from the CSV: the same cells, no simulation
    for a, b in zip(again["cells"], out["cells"], strict=True):
        assert a["fall_fraction"] == b["fall_fraction"] and abs(a["rmse_vx_mean"] - b["rmse_vx_mean"]) < 1e-5
    assert "rmse_vx_survivors" in again["cells"][0]
    with pytest.raises(ValueError, match="not the one asked for"):
        fig.main(dataclasses.replace(cfg, slopes=(0.0,)))


def test_fig_alip_comparison_smoke(tmp_path):
    import fig_alip_comparison as fig  # noqa: PLC0415

    out = fig.main(fig.Config(robots=("rabbit",), checkpoints=(RABBIT_CKPT,), worlds=1, seconds=1.0, out=tmp_path,
                              wandb=False))
    assert [(r["robot"], r["controller"]) for r in out["table"]] == [("rabbit", "HL-RL"), ("rabbit", "ALIP")]
    assert all(r["falls"] == 0 and np.isfinite(r["L_com_abs_mean_slow"]) for r in out["table"])
    assert (tmp_path / "alip_comparison.png").stat().st_size > 1000


def test_missing_checkpoint_is_an_error(tmp_path):
    import fig_slope_grid as fig  # noqa: PLC0415
    import pytest  # noqa: PLC0415

    from tsl_rl.checkpoint import CheckpointError  # noqa: PLC0415

    with pytest.raises(CheckpointError, match="missing.pt"):
        fig.main(fig.Config(checkpoint=tmp_path / "missing.pt", speeds=(0.5,), slopes=(0.0,), episodes=1,
                            seconds=1.0, settle_s=0.5, out=tmp_path, wandb=False))


def test_fig_force_push_smoke(tmp_path):
    import fig_force_push as fig  # noqa: PLC0415

    out = fig.main(fig.Config(checkpoint=RABBIT_CKPT, forces=(0.0, 40.0), durations=(0.15,), phases=(0.5,),
                              repeats=1, warmup_s=0.6, survive_s=0.6, recover_s=1.0, recover_window_s=0.5,
                              out=tmp_path, wandb=False))
    assert [r["force_n"] for r in out["rows"]] == [0.0, 40.0]
    assert all(r["push_start_s"] >= 0.6 for r in out["rows"]) and out["rows"][0]["survived"] == 1
    # recovery: the largest |v_avg - v_d| over 1.0-1.5 s after the push ended, for survivors
    assert all(r["v_err_recovered"] < 1.0 for r in out["rows"] if r["survived"])
    assert (tmp_path / "force_push_rabbit.png").stat().st_size > 1000
    assert "v_err_recovered" in (tmp_path / "force_push_rabbit.csv").read_text().splitlines()[0]


def test_play_renders_gif_offscreen(tmp_path):
    import play  # noqa: PLC0415
    import pytest  # noqa: PLC0415

    try:
        out = play.render_gif(play.Config(checkpoint=RABBIT_CKPT, seconds=0.6, out=tmp_path / "r.gif", width=96,
                                          height=64))
    except play.RenderingUnavailable as e:
        pytest.skip(str(e))
    from PIL import Image  # noqa: PLC0415

    im = Image.open(out["path"])
    assert out["frames"] == 20 and im.n_frames == 20 and im.size == (96, 64) and not out["fell"]


def test_make_results_doc_from_committed_csvs(tmp_path):
    import make_results_doc as doc  # noqa: PLC0415

    root = Path(__file__).resolve().parents[1]
    text = doc.main(doc.Config(results=root / "results", out=tmp_path / "results.md"))
    assert text.startswith("# Results against the paper") and (tmp_path / "results.md").read_text() == text
    assert "| ideal | FL |" in text  # the committed ALIP-prediction table
    # Digit's held-out acceptance, a column per seed, read from the committed acceptance.csv files
    assert "Held-out acceptance of `paper3_s1`'s final checkpoint" in text
    assert "| STAIRS: falls | 0 (pass) | 0 (pass) | <= 0 |" in text
    # the mean over training seeds (paper3_mean_seed*.csv): which runs it averages, mean and range per seed
    assert "Mean over the training seeds of `paper3` (`paper3_s1`, `paper3_s2`" in text
    assert re.search(r"\| STAIRS: falls \| [0-9.]+ \((pass|fail); [0-9.]+\.\.[0-9.]+\) \| ", text)
    # Digit's figure rows are the chosen run's held-out evaluation, not the older figure-recipe files
    assert "(../results/digit_ppo/paper3_s1_seed424242/slope_grid/slope_grid_digit.png)" in text
    assert "(../results/fig_slope_grid/slope_grid_digit.png)" not in text
    assert "## Policy actions, digit" in text and "History: the first from-scratch run" in text
    assert "Held-out acceptance of `robust_s1`'s final checkpoint (`results/rabbit_slope/" in text  # planar, slopes
    other = doc.main(doc.Config(results=root / "results", out=tmp_path / "b.md", digit_run="paper_s1",
                                digit_seed=31337))
    assert "(../results/digit_ppo/paper_s1_seed31337/force_push/force_push_digit.png)" in other
    with pytest.raises(SystemExit, match="--digit-run 'paper9_s1' --digit-seed 424242: no .*expected one of"):
        doc.main(doc.Config(results=root / "results", out=tmp_path / "c.md", digit_run="paper9_s1"))
    assert not (tmp_path / "c.md").exists()


def test_evaluation_uses_the_training_env_overrides(tmp_path, actor_checkpoint):
    """An end-to-end checkpoint is evaluated with the PD gains it was trained with (from its
    recipe), not the env defaults."""
    from envs import EnvFactory  # noqa: PLC0415
    from tsl_rl.experiment import run_policy, training_env_overrides  # noqa: PLC0415

    ck = actor_checkpoint("rabbit_e2e", kp=(200.0,) * 4, kd=(20.0,) * 4)
    over = training_env_overrides(ck)
    assert over["kp"] == (200.0,) * 4 and over["kd"] == (20.0,) * 4
    logs, env, _ = run_policy(ck, "rabbit_e2e", 1, 900_001, env_factory=EnvFactory, episode_steps=3)
    assert env.cfg.joint_pd.kp == (200.0,) * 4 and np.allclose(env.model.actuator_gainprm[:, 0], 200.0)
    assert training_env_overrides(tmp_path / "none.pt") == {}


def test_a_stochastic_evaluation_draws_actions_with_the_scaled_training_std(actor_checkpoint):
    """run_policy(std_scale=S) rolls the actor out with its exploration noise times S: the action
    noise about the deterministic rollout's actions scales with S, and a bad S is refused by name."""
    from envs import EnvFactory  # noqa: PLC0415
    from tsl_rl.experiment import run_policy  # noqa: PLC0415

    ck = actor_checkpoint("rabbit")
    det, _, _ = run_policy(ck, "rabbit", 2, 900_001, env_factory=EnvFactory, episode_steps=1)
    spread = {}
    for s in (1.0, 0.25):
        logs, _, _ = run_policy(ck, "rabbit", 2, 900_001, env_factory=EnvFactory, episode_steps=1, std_scale=s)
        again, _, _ = run_policy(ck, "rabbit", 2, 900_001, env_factory=EnvFactory, episode_steps=1, std_scale=s)
        assert np.array_equal(logs["action"], again["action"])  # seeded
        spread[s] = np.abs(logs["action"][0] - det["action"][0]).mean()  # the first step: same state
    assert spread[1.0] > 0 and 2.5 < spread[1.0] / spread[0.25] < 6.0, spread  # ~4x
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="std_scale must be a finite number > 0"):
            run_policy(ck, "rabbit", 1, 900_001, env_factory=EnvFactory, episode_steps=1, std_scale=bad)


ROOT = Path(__file__).resolve().parents[1]


def test_checkpoints_know_their_robot(actor_checkpoint):
    """A Digit actor loads as Digit without --robot and is refused as Rabbit (both have 9-d
    observations and 4-d actions: before, it loaded into Rabbit and gave plausible numbers); the
    play recipe builds Digit's env and camera (before: AttributeError on env.task.torso_body)."""
    import play  # noqa: PLC0415

    from envs import EnvFactory  # noqa: PLC0415
    from tsl_rl.checkpoint import resolve_env, trained_env  # noqa: PLC0415
    from tsl_rl.experiment import run_policy  # noqa: PLC0415

    digit = actor_checkpoint("digit")
    assert trained_env(digit) == "digit" and resolve_env(digit) == "digit"
    assert trained_env(RABBIT_CKPT) == "rabbit"  # from its run's recipe.json beside it
    assert trained_env(actor_checkpoint("digit_e2e")) == "digit_e2e"
    with pytest.raises(ValueError, match="trained on env 'digit', not 'rabbit'"):
        run_policy(digit, "rabbit", 1, 900_001, env_factory=EnvFactory, episode_steps=2)
    with pytest.raises(ValueError, match="trained on env 'digit'"):
        play.load(play.Config(checkpoint=digit, robot="rabbit", seconds=0.1))
    env, actor = play.load(play.Config(checkpoint=digit, seconds=0.1))
    assert env.base_env.cfg.robot == "digit"
    assert play.tracking_camera(env.base_env).trackbodyid == env.base_env.worlds[0].base_body


def test_one_preset_convention_across_the_training_recipes():
    """`--preset NAME`, `--preset=NAME` and the positional NAME give the same config in the planar
    recipes (as in digit_ppo.py); an unknown name is refused with the choices."""
    import digit_ppo  # noqa: PLC0415
    import task_space_ppo  # noqa: PLC0415

    a = task_space_ppo.preset_cli("rabbit", ["slope_w1", "--train.seed", "3"])
    b = task_space_ppo.preset_cli("rabbit", ["--preset", "slope_w1", "--train.seed", "3"])
    c = task_space_ppo.preset_cli("rabbit", ["--train.seed", "3", "--preset=slope_w1"])
    assert a == b == c and a.train.seed == 3 and a.speed_reward_scale == 1.0 and a.slope_min_deg == -20.0
    with pytest.raises(SystemExit, match="unknown preset 'slopes'"):
        task_space_ppo.preset_cli("walker2d", ["--preset", "slopes"])
    assert digit_ppo.parse(["--preset", "quick"]) == digit_ppo.parse(["quick"])


@pytest.mark.parametrize("env", ["digit", "digit_e2e", "rabbit", "rabbit_e2e", "walker2d", "walker2d_e2e"])
def test_play_renders_every_trained_env(env, tmp_path, actor_checkpoint):
    """play.py takes each env from its checkpoint and renders it offscreen (GIF), the 3D ones with a
    lateral command; MP4 for one planar and one 3D env."""
    import play  # noqa: PLC0415

    three_d = env.startswith("digit")
    suffix = ".mp4" if env in ("rabbit", "digit") else ".gif"
    ck = RABBIT_CKPT if env == "rabbit" else actor_checkpoint(env)
    cfg = play.Config(checkpoint=ck, seconds=0.3, out=tmp_path / f"{env}{suffix}",
                      width=64, height=48, speed_y=0.2 if three_d else 0.0)
    try:
        out = play.render_video(cfg)
    except play.RenderingUnavailable as e:
        pytest.skip(str(e))
    assert out["frames"] == 10 and out["path"].stat().st_size > 500
    if suffix == ".mp4":
        import imageio_ffmpeg  # noqa: PLC0415

        reader = imageio_ffmpeg.read_frames(str(out["path"]))
        meta = next(reader)
        frames = list(reader)
        assert meta["size"] == (64, 48) and abs(meta["fps"] - 1 / 0.03) < 0.1
        assert len(frames) == 10 and len(frames[0]) == 64 * 48 * 3
    if not three_d:
        with pytest.raises(ValueError, match="speed_y is a lateral command"):
            play.load(play.Config(checkpoint=ck, speed_y=0.1))
    with pytest.raises(ValueError, match="suffix must be one of"):
        play.render_video(play.Config(checkpoint=ck, out=tmp_path / "x.avi"))


def test_plot_training_writes_the_png_it_is_given(tmp_path):
    import plot_training  # noqa: PLC0415

    run = ROOT / "tests/fixtures/run_rabbit_slope_s1"
    assert plot_training.main(plot_training.Config(run_dir=run, out=tmp_path / "x.png")) == tmp_path / "x.png"
    assert (tmp_path / "x.png").is_file() and (tmp_path / "metrics.csv").is_file()
    assert plot_training.main(plot_training.Config(run_dir=run, out=tmp_path / "d")) == tmp_path / "d" / "curves.png"
    with pytest.raises(ValueError, match="no metrics.csv"):
        plot_training.main(plot_training.Config(run_dir=tmp_path / "nothing", out=tmp_path / "y.png"))


def test_digit_paper_preset_is_the_documented_recipe():
    """`digit_ppo.py --preset paper` is one recipe from the first iteration to the last: 300-step
    episodes, 36 worlds (2 workers x 18) = 10,800 samples, the paper's command and slope ranges and
    reward width, commands redrawn 0.02 per step with half as ramps, gamma 0.95 (at 0.99 the critic
    did not learn: results/digit_ppo/README.md)."""
    import digit_ppo  # noqa: PLC0415

    cfg = digit_ppo.parse(["--preset", "paper"])
    t = cfg.train
    assert (t.steps_per_iter, t.collector.workers * cfg.num_worlds, t.iterations) == (300, 36, 600)
    assert (t.ppo.gamma, t.ppo.lr, t.policy.hidden) == (0.95, 3e-4, 256)
    # nothing depends on the iteration count, so a run to iteration 300 is the first half of one to 600
    assert t.ppo.lr_final <= 0 and t.ppo.lr_at(1, 300) == t.ppo.lr_at(300, 600) == t.ppo.lr
    assert (cfg.slope_min_deg, cfg.slope_max_deg, cfg.speed_reward_scale) == (0.0, 10.0, 1.0)
    assert (cfg.speed_resample_prob, cfg.speed_ramp_prob) == (0.02, 0.5)


def test_digit_acceptance_reads_the_evaluations(tmp_path):
    """recipes/acceptance.py (--robot digit) judges each criterion from the evaluation outputs: on iteration
    475's committed command grid and push grid it fails where the README says (falls at 1.5 m/s,
    80 % of pushes), a STAIRS trace within / beyond 0.15 m/s of its stairs passes / fails, and a
    missing evaluation is 'missing', never a pass."""
    import json  # noqa: PLC0415
    import shutil  # noqa: PLC0415

    import acceptance as acc  # noqa: PLC0415

    root = Path(__file__).resolve().parents[1]
    (tmp_path / "command_grid").mkdir()
    shutil.copy(root / "tests/fixtures/digit_iter475/slope_grid_digit_cells.csv", tmp_path / "command_grid")
    (tmp_path / "force_push").mkdir()
    shutil.copy(root / "tests/fixtures/digit_iter475/force_push_digit.csv", tmp_path / "force_push")
    rows = {r["criterion"]: r for r in acc.main(acc.Config(folders=(tmp_path,)))}
    assert rows["command grid: fall fraction, worst cell"]["result"] == "fail"  # 3 of 3 fell at (1.5, +0.5)
    push = rows["push grid: survived fraction (0 N left out)"]
    assert push["result"] == "fail" and abs(push["measured"] - 0.8) < 1e-9 and abs(push["margin"] + 0.15) < 1e-9
    assert rows["SWEEP"]["result"] == rows["slope grid"]["result"] == "missing"
    assert rows["push grid: |v_avg - v_d| from 3 s after pushes <= 0.5 s, worst episode"]["result"] == "missing"
    grid = (tmp_path / "force_push" / "force_push_digit.csv").read_text().splitlines()  # as a new grid writes it
    # iteration 475's grid has one initial state; the second (column repeat) makes it the criterion's grid
    grid += [",".join(r.split(",")[:6] + ["1"] + r.split(",")[7:]) for r in grid[1:]]
    short = [i for i, r in enumerate(grid[1:], 1) if r.split(",")[4] in ("0.15", "0.5")]  # duration_s
    survived = [i for i in short if grid[i].split(",")[8] == "1"]
    recovery = "push grid: |v_avg - v_d| from 3 s after pushes <= 0.5 s, worst episode"
    for slow, verdict in ((0.1, "pass"), (0.3, "fail")):
        lines = [grid[0] + ",v_err_recovered"] + [r + (f",{slow}" if i == survived[0] else ",0.05")
                                                 for i, r in enumerate(grid[1:], 1)]
        for i in short:  # every short push survived, for the pass case
            lines[i] = lines[i].split(",")
            lines[i][8] = "1"
            lines[i] = ",".join(lines[i])
        (tmp_path / "force_push" / "force_push_digit.csv").write_text("\n".join(lines) + "\n")
        rows = {r["criterion"]: r for r in acc.main(acc.Config(folders=(tmp_path,)))}
        assert rows[recovery]["result"] == verdict and abs(rows[recovery]["measured"] - slow) < 1e-12
    lines[short[0]] = ",".join(lines[short[0]].split(",")[:8] + ["0", "3.1", "nan"])  # one short push fell
    (tmp_path / "force_push" / "force_push_digit.csv").write_text("\n".join(lines) + "\n")
    rows = {r["criterion"]: r for r in acc.main(acc.Config(folders=(tmp_path,)))}
    assert rows[recovery]["result"] == "fail" and rows[recovery]["measured"] == float("inf")
    assert (tmp_path / "acceptance.csv").is_file()

    (tmp_path / "stairs").mkdir()
    t = np.arange(1, 501) * 0.03
    cmd = np.array([next(v for s, v in reversed(acc.STAIRS) if s <= x - 1e-9) for x in t])
    for offset, verdict in ((0.1, "pass"), (0.2, "fail")):
        lines = ["t_s,v_cmd,v_avg_0,v_avg_1"] + [f"{a:.5f},{c:.5f},{c + offset:.5f},{c + offset:.5f}"
                                                 for a, c in zip(t, cmd, strict=True)]
        (tmp_path / "stairs" / "stairs.csv").write_text("\n".join(lines) + "\n")
        (tmp_path / "stairs" / "stairs_summary.json").write_text(json.dumps(
            {"settle_steps": 50, "falls": 0, "fell_per_world": [0, 0], "speed_rmse_settled_max": offset}))
        rows = {r["criterion"]: r for r in acc.main(acc.Config(folders=(tmp_path,)))}
        stair = rows["STAIRS: |settled mean v_avg - command|, worst stair"]
        assert stair["result"] == verdict and abs(stair["measured"] - offset) < 1e-6
        assert rows["STAIRS: settled RMSE, worst world"]["result"] == rows["STAIRS: falls"]["result"] == "pass"


def test_planar_acceptance_reads_the_committed_evaluations_and_averages_seeds(tmp_path):
    """recipes/acceptance.py --robot rabbit judges the committed held-out evaluations of the
    slope-trained Rabbit as its README does (14.8 % falls within +/-10 deg, 66 % of the pushes);
    over two seeds' folders each criterion is the mean, with both seeds' values, and a seed
    without an evaluation makes the mean 'missing'."""
    import shutil  # noqa: PLC0415

    import acceptance as acc  # noqa: PLC0415

    src = Path(__file__).resolve().parents[1] / "tests/fixtures"
    for run in ("s1", "w1_s1"):
        for sub, name in (("slope_grid", "slope_grid_rabbit_cells.csv"), ("force_push", "force_push_rabbit.csv"),
                          ("speed_tracking", "speed_tracking_rmse.csv")):
            (tmp_path / run / sub).mkdir(parents=True, exist_ok=True)
            shutil.copy(src / f"rabbit_slope_{run}" / name, tmp_path / run / sub / name)
    rows = {r["criterion"]: r for r in acc.main(acc.Config(folders=(tmp_path / "s1",), robot="rabbit"))}
    near = rows["slope grid: fall fraction within +/-10 deg"]
    assert near["result"] == "fail" and abs(near["measured"] - 0.148) < 1e-3
    push = rows["push grid: survived fraction (0 N left out)"]
    assert push["result"] == "fail" and abs(push["measured"] - 0.66) < 0.01
    assert rows["slope grid: v_x RMSE within +/-10 deg (surviving episodes)"]["bound"] == 0.2
    ratios = [r for k, r in rows.items() if "ID-QP / FL" in k]
    assert len(ratios) == 4 and all(r["result"] in ("pass", "fail") for r in ratios)
    both = acc.main(acc.Config(folders=(tmp_path / "s1", tmp_path / "w1_s1"), robot="rabbit",
                               out=tmp_path / "mean.csv"))
    each = [{r["criterion"]: r for r in acc.table(tmp_path / run, "rabbit")} for run in ("s1", "w1_s1")]
    for r in both:
        if r["result"] != "missing":
            vals = [e[r["criterion"]]["measured"] for e in each]
            assert abs(r["measured"] - np.mean(vals)) < 1e-12 and r["seed_min"] == min(vals) and r["seeds"] == 2
    assert (tmp_path / "mean.csv").is_file() and (tmp_path / "s1" / "acceptance.csv").is_file()
    (tmp_path / "w1_s1" / "force_push" / "force_push_rabbit.csv").unlink()
    both = {r["criterion"]: r for r in acc.main(acc.Config(folders=(tmp_path / "s1", tmp_path / "w1_s1"),
                                                           robot="rabbit", out=tmp_path / "mean.csv"))}
    assert both["push grid"]["result"] == both["push grid: survived fraction (0 N left out)"]["result"] == "missing"
    assert "w1_s1" in both["push grid: survived fraction (0 N left out)"]["detail"]
    assert both["slope grid: fall fraction within +/-10 deg"]["result"] == "fail"  # the others still judged
    with pytest.raises(ValueError, match="robot must be"):
        acc.Config(folders=(tmp_path,), robot="hopper")


def test_evaluate_policy_slope_is_explicit(tmp_path, actor_checkpoint):
    """evaluate_policy.py runs Digit on its training slopes (0..10 deg, one per world) unless
    --slope-deg sets one (0: flat, as the acceptance's SWEEP and STAIRS); the summary names them."""
    import evaluate_policy as ev  # noqa: PLC0415

    ck = actor_checkpoint("digit")
    drawn = ev.main(ev.Config(checkpoint=ck, worlds=2, out=tmp_path, name="drawn"))["slope_deg_per_world"]
    flat = ev.main(ev.Config(checkpoint=ck, worlds=2, out=tmp_path, name="flat", slope_deg=0.0))
    assert all(0.0 <= a <= 10.0 for a in drawn) and max(drawn) > 0.5
    assert flat["slope_deg_per_world"] == [0.0, 0.0]


def test_evaluate_policy_takes_the_compiled_qp_solver(tmp_path, actor_checkpoint):
    """--compiled-qp picks the compiled TSID's QP solver (the summary names it); a planar env,
    which has no TSID, refuses it by name."""
    import evaluate_policy as ev  # noqa: PLC0415

    ck = actor_checkpoint("digit")
    out = ev.main(ev.Config(checkpoint=ck, worlds=1, out=tmp_path, name="gi", compiled_qp="eiquadprog", slope_deg=0.0))
    assert out["compiled_qp"] == "eiquadprog"
    with pytest.raises(ValueError, match="compiled_qp='eiquadprog' is a TSID setting; env 'rabbit'"):
        ev.main(ev.Config(checkpoint=RABBIT_CKPT, worlds=1, out=tmp_path, compiled_qp="eiquadprog"))


def test_digit_acceptance_sweep_settled_rmse_is_undefined_and_unmeasured_recoveries_never_pass(tmp_path):
    """Each SWEEP command lasts 1.5 s, the settle time, so no SWEEP step is settled: the criterion
    reads 'undefined' (with the every-step RMSE beside it as 'info'), never a pass and never a
    silent nan. A push survivor whose recovery window did not fit (nan) is unmeasured: with every
    measured one inside the bound the result is 'missing'; a measured one outside makes it 'fail';
    one that fell after the survival window has not recovered (inf)."""
    import json  # noqa: PLC0415

    import acceptance as acc  # noqa: PLC0415

    (tmp_path / "sweep").mkdir()
    (tmp_path / "sweep" / "sweep_summary.json").write_text(json.dumps(
        {"settle_steps": 50, "falls": 0, "fell_per_world": [0, 0], "speed_rmse_settled_max": float("nan"),
         "speed_rmse_max": 0.31}))
    rows = {r["criterion"]: r for r in acc.profiles(tmp_path)}
    assert rows["SWEEP: settled RMSE, worst world"]["result"] == "undefined"
    info = [r for k, r in rows.items() if k.startswith("SWEEP: RMSE over every step")]
    assert len(info) == 1 and info[0]["result"] == "info" and info[0]["measured"] == 0.31
    assert rows["SWEEP: falls"]["result"] == "pass"
    (tmp_path / "force_push").mkdir()
    header = "robot,checkpoint,checkpoint_sha256,force_n,duration_s,phase,repeat,push_start_s,survived,t_fall_s," \
             "v_err_recovered"
    recovery = "push grid: |v_avg - v_d| from 3 s after pushes <= 0.5 s, worst episode"
    for worst, verdict in ((0.1, "missing"), (0.3, "fail")):
        lines = [header, f"digit,c,s,40,0.15,0,0,2.1,1,nan,{worst}", "digit,c,s,-40,0.15,0,0,2.9,1,nan,nan"]
        (tmp_path / "force_push" / "force_push_digit.csv").write_text("\n".join(lines) + "\n")
        row = {r["criterion"]: r for r in acc.push_grid(tmp_path)}[recovery]
        assert row["result"] == verdict and row["measured"] == worst and "1 survivors unmeasured" in row["detail"]
    lines[2] = "digit,c,s,-40,0.15,0,0,2.9,1,7.2,nan"  # survived the 3 s window, fell after it: not recovered
    (tmp_path / "force_push" / "force_push_digit.csv").write_text("\n".join(lines) + "\n")
    row = {r["criterion"]: r for r in acc.push_grid(tmp_path)}[recovery]
    assert row["result"] == "fail" and row["measured"] == float("inf") and "unmeasured" not in row["detail"]


def test_acceptance_judges_only_the_defined_grids_and_counts_falls_against_the_criteria(tmp_path):
    """A grid that differs from its criterion's definition (a cell absent, other episodes per cell,
    one initial state) cannot pass: its passes read 'missing', with the difference in the detail; a
    command-grid cell whose every episode fell before the settle time is the worst cell (inf), not
    skipped; a summary with another settle time still has its falls judged; a push episode without a
    survival value is unmeasured; STAIRS' per-stair means leave fallen worlds out (all fallen: inf);
    the planar RMSE criterion is pooled, with its worst cell beside it as 'info'; a folder with
    evaluations of two checkpoints cannot pass."""
    import json  # noqa: PLC0415
    import shutil  # noqa: PLC0415

    import acceptance as acc  # noqa: PLC0415

    root = Path(__file__).resolve().parents[1]
    (tmp_path / "command_grid").mkdir()
    cells_path = tmp_path / "command_grid" / "slope_grid_digit_cells.csv"
    shutil.copy(root / "tests/fixtures/digit_iter475/slope_grid_digit_cells.csv", cells_path)
    header, *cells = cells_path.read_text().splitlines()
    cols = header.split(",")
    good = []
    for line in cells:  # every cell walks inside the bounds
        c = dict(zip(cols, line.split(","), strict=True))
        c.update(rmse_vx_mean="0.1", rmse_vy_mean="0.1", fall_fraction="0")
        good.append(",".join(c[k] for k in cols))
    cells_path.write_text("\n".join([header, *good]) + "\n")
    rows = {r["criterion"]: r for r in acc.command_grid(tmp_path)}
    assert {r["result"] for r in rows.values()} == {"pass"}
    cells_path.write_text("\n".join([header, *good[1:]]) + "\n")  # one cell absent
    rows = acc.command_grid(tmp_path)
    assert {r["result"] for r in rows} == {"missing"} and all("1 of 18 cells absent" in r["detail"] for r in rows)
    nan_cell = good[0].split(",")
    nan_cell[cols.index("rmse_vx_mean")] = "nan"
    cells_path.write_text("\n".join([header, ",".join(nan_cell), *good[1:]]) + "\n")
    rows = {r["criterion"]: r for r in acc.command_grid(tmp_path)}
    worst = rows["command grid: settled v_x RMSE, worst cell"]
    assert worst["result"] == "fail" and worst["measured"] == float("inf") and "settle time" in worst["detail"]

    (tmp_path / "stairs").mkdir()
    (tmp_path / "stairs" / "stairs_summary.json").write_text(json.dumps(
        {"settle_steps": 25, "falls": 1, "fell_per_world": [1, 0], "speed_rmse_settled_max": 0.1}))
    rows = {r["criterion"]: r for r in acc.profiles(tmp_path)}
    assert rows["STAIRS: falls"]["result"] == "fail" and rows["STAIRS: settled RMSE"]["result"] == "missing"
    t = np.arange(1, 501) * 0.03
    cmd = np.array([next(v for s, v in reversed(acc.STAIRS) if s <= x - 1e-9) for x in t])
    lines = ["t_s,v_cmd,v_avg_0,v_avg_1"] + [f"{a:.5f},{c:.5f},{c + 3.0:.5f},{c + 0.05:.5f}"  # world 0 fell
                                             for a, c in zip(t, cmd, strict=True)]
    (tmp_path / "stairs" / "stairs.csv").write_text("\n".join(lines) + "\n")
    stair = {r["criterion"]: r for r in acc.profiles(tmp_path)}["STAIRS: |settled mean v_avg - command|, worst stair"]
    assert stair["result"] == "pass" and abs(stair["measured"] - 0.05) < 1e-6 and "1 fallen worlds" in stair["detail"]
    (tmp_path / "stairs" / "stairs_summary.json").write_text(json.dumps(
        {"settle_steps": 50, "falls": 2, "fell_per_world": [1, 1], "speed_rmse_settled_max": 0.1}))
    stair = {r["criterion"]: r for r in acc.profiles(tmp_path)}["STAIRS: |settled mean v_avg - command|, worst stair"]
    assert stair["result"] == "fail" and stair["measured"] == float("inf")

    (tmp_path / "force_push").mkdir()
    push = root / "results/digit_ppo/paper3_s1_seed424242/force_push/force_push_digit.csv"
    grid = push.read_text().splitlines()
    rows = {r["criterion"]: r for r in acc.push_grid(tmp_path.parent / "none")}
    assert rows["push grid"]["result"] == "missing"
    short_survivor = next(i for i, r in enumerate(grid[1:], 1) if r.split(",")[4] == "0.15" and r.split(",")[8] == "1")
    blank = grid[short_survivor].split(",")
    blank[8] = ""
    grid[short_survivor] = ",".join(blank)
    (tmp_path / "force_push" / "force_push_digit.csv").write_text("\n".join(grid) + "\n")
    rows = {r["criterion"]: r for r in acc.push_grid(tmp_path)}
    assert rows["push grid: survived fraction (0 N left out)"]["result"] == "missing"
    assert "1 survivors unmeasured" in rows["push grid: |v_avg - v_d| from 3 s after pushes <= 0.5 s, worst episode"][
        "detail"]
    one_state = [grid[0]] + [r for r in grid[1:] if r.split(",")[6] == "0"]
    (tmp_path / "force_push" / "force_push_digit.csv").write_text("\n".join(one_state) + "\n")
    rows = acc.push_grid(tmp_path)
    assert all("push grid differs from the criterion's: repeat [0.0], expected 2 values" in r["detail"] for r in rows)

    planar = tmp_path / "rabbit"
    shutil.copytree(root / "results/rabbit_slope/robust_s1_seed424242", planar)
    rows = {r["criterion"]: r for r in acc.table(planar, "rabbit")}
    info = rows["slope grid: v_x RMSE within +/-10 deg, worst cell (for reference; not a criterion)"]
    assert info["result"] == "info" and abs(info["measured"] - 0.351) < 1e-3 and "14 of 45 cells" in info["detail"]
    assert rows["slope grid: v_x RMSE within +/-10 deg (surviving episodes)"]["result"] == "pass"
    grid_path = planar / "slope_grid" / "slope_grid_rabbit_cells.csv"
    head, *rest = grid_path.read_text().splitlines()
    episodes = head.split(",").index("episodes")
    rest = [",".join(v if i != episodes else "2" for i, v in enumerate(r.split(","))) for r in rest]
    grid_path.write_text("\n".join([head, *rest]) + "\n")
    rows = {r["criterion"]: r for r in acc.table(planar, "rabbit")}
    near = rows["slope grid: fall fraction within +/-10 deg"]
    assert near["result"] == "missing" and "episodes per cell [2.0], expected 3" in near["detail"]
    track = planar / "speed_tracking" / "speed_tracking_rmse.csv"  # another checkpoint's evaluation in the folder
    track.write_text(track.read_text().replace("checkpoint_iter550.pt", "checkpoint_iter540.pt"))
    rows = acc.table(planar, "rabbit")
    assert "pass" not in {r["result"] for r in rows} and all("name 2 checkpoints" in r["detail"] for r in rows)
    shutil.copytree(planar, tmp_path / "rabbit_again")  # the same checkpoint twice is not two training seeds
    with pytest.raises(ValueError, match="evaluate the same checkpoint"):
        acc.main(acc.Config(folders=(planar, tmp_path / "rabbit_again"), robot="rabbit", out=tmp_path / "m.csv"))
