import dataclasses
import json
import re
import sys
from pathlib import Path

import digit_ppo
import gym_ppo
import numpy as np
import pytest
import task_space_ppo


@pytest.mark.parametrize("robot", ["rabbit", "walker2d"])
def test_task_space_ppo_smoke(robot, tmp_path):
    cfg = task_space_ppo.presets(robot)["smoke"]
    cfg = dataclasses.replace(cfg, train=dataclasses.replace(
        cfg.train, log=dataclasses.replace(cfg.train.log, run_dir=str(tmp_path))))
    m = task_space_ppo.main(robot, cfg)
    assert m["iteration"] == 2 and m["frames"] == 2 * 2 * 40
    assert (tmp_path / "eval.csv").read_text().count("\n") == 2
    assert len(list((tmp_path / "checkpoints").glob("iter_*.pt"))) == 1


def test_reward_weights_reach_training_and_evaluation(tmp_path):
    """Config.reward_weights sets the reward terms' weights of the training and the evaluation env
    (recipe.json); left empty, the env's own (the paper's) stay, so no earlier run's config changes;
    a wrong length is refused naming the field."""
    cfg = task_space_ppo.presets("rabbit")["smoke"]
    assert cfg.reward_weights == ()
    cfg = dataclasses.replace(cfg, reward_weights=(0.6, 0.0, 0.0, 0.4), train=dataclasses.replace(
        cfg.train, iterations=1, log=dataclasses.replace(cfg.train.log, run_dir=str(tmp_path))))
    task_space_ppo.main("rabbit", cfg)
    recipe = json.loads((tmp_path / "recipe.json").read_text())
    assert recipe["train_env"]["reward_weights"] == recipe["eval_env"]["reward_weights"] == [0.6, 0.0, 0.0, 0.4]
    with pytest.raises(ValueError, match="reward_weights"):
        task_space_ppo.main("rabbit", dataclasses.replace(cfg, reward_weights=(1.0, 0.0)))


def _digit_cfg(tmp_path, iterations, **log):
    cfg = digit_ppo.digit_preset("smoke")
    return dataclasses.replace(cfg, train=dataclasses.replace(
        cfg.train, iterations=iterations, log=dataclasses.replace(cfg.train.log, run_dir=str(tmp_path), **log)))


def test_digit_ppo_smoke_and_cli(tmp_path):
    """recipes/digit_ppo.py: one PPO iteration on the 3D TSID env, an evaluation episode, a
    checkpoint; the CLI maps --preset / --collector / --ray-address / --workers and tyro overrides."""
    default = digit_ppo.parse([])
    assert default.train.policy.hidden == 256 and default.slope_max_deg == 10.0
    assert default.train.collector.backend == "multiprocess" and default.train.log.progress
    assert default.train.log.wandb and not default.train.log.wandb_online  # offline W&B
    ray = digit_ppo.parse(["--ray-address", "10.0.0.1:6379", "--workers", "32", "--train.ppo.lr", "1e-4"])
    assert (ray.train.collector.backend, ray.train.collector.ray_address, ray.train.collector.workers) == \
        ("ray", "10.0.0.1:6379", 32) and ray.train.ppo.lr == 1e-4
    assert digit_ppo.parse(["--preset", "quick", "--resume", "runs/x"]).resume == "runs/x"
    # the --preset of cluster.submit's job command
    from cluster.submit import entrypoint  # noqa: PLC0415

    cmd = entrypoint("recipes/digit_ppo.py", "smoke", 3, "digit", ["--collector", "ray", "--workers", "8"])
    job = digit_ppo.parse(cmd.split()[2:])
    assert job.train.seed == 3 and job.train.policy.hidden == 32 and job.train.collector.workers == 8
    assert job.train.log.run_dir == "runs/digit-smoke-s3" and not job.train.log.progress
    with pytest.raises(ValueError, match="unknown preset"):
        digit_ppo.digit_preset("huge")
    m = task_space_ppo.main("digit", _digit_cfg(tmp_path, 1))
    assert m["iteration"] == 1 and m["frames"] == 2 * 8
    assert (tmp_path / "eval.csv").read_text().count("\n") == 2
    assert len(list((tmp_path / "checkpoints").glob("iter_*.pt"))) == 1
    recipe = json.loads((tmp_path / "recipe.json").read_text())
    assert recipe["env"] == "digit" and recipe["train_env"]["tsid"]["compiled_qp"] == "eiquadprog"  # the default


def test_start_settings_reach_training_and_evaluation_and_paper3_starts_upright(tmp_path):
    """Config.first_stance and Config.upright_start reach both the training and the evaluation env
    (recipe.json); an env without them refuses them by name. 'paper3' is 'paper2' with upright
    starts on slopes and the base height following the slope, nothing else."""
    paper3, paper2 = digit_ppo.parse(["--preset", "paper3"]), digit_ppo.parse(["--preset", "paper2"])
    assert paper3.upright_start and not paper2.upright_start and paper3.train.log.run_dir == "runs/digit_paper3"
    assert paper3.height_follows_slope and not paper2.height_follows_slope
    assert dataclasses.replace(paper3, upright_start=False, height_follows_slope=False, train=dataclasses.replace(
        paper3.train, log=paper2.train.log)) == paper2
    assert all(digit_ppo.parse(["--preset", p]).first_stance == "" for p in digit_ppo.PRESETS)
    cfg = dataclasses.replace(_digit_cfg(tmp_path, 1), first_stance="random", upright_start=True,
                              height_follows_slope=True)
    task_space_ppo.main("digit", cfg)
    recipe = json.loads((tmp_path / "recipe.json").read_text())
    for env in ("train_env", "eval_env"):
        assert recipe[env]["first_stance"] == "random" and recipe[env]["upright_start"] is True
        assert recipe[env]["gait"]["height_follows_slope"] is True
    # evaluations of the checkpoint (run_policy, the figures, the acceptance) start the same way
    from tsl_rl.experiment import training_env_overrides  # noqa: PLC0415

    ck = next((tmp_path / "checkpoints").glob("iter_*.pt"))
    assert training_env_overrides(ck) == {"first_stance": "random", "upright_start": True,
                                          "gait": {"height_follows_slope": True}}
    for key, value in (("first_stance", "random"), ("upright_start", True)):
        rabbit = dataclasses.replace(task_space_ppo.presets("rabbit")["smoke"], **{key: value})
        with pytest.raises(ValueError, match=key):
            task_space_ppo.main("rabbit", rabbit)


def test_paper4_is_paper3_with_half_the_std_and_the_tsid_height_weight_10(tmp_path):
    """'paper4' differs from 'paper3' in the exploration std (0.05 of each action range) and the
    TSID's w_height (10) only; Config.tsid_w_height reaches the training and the evaluation env and
    every later evaluation of the checkpoint (training_env_overrides); a bad weight, or an env
    without a TSID, is refused by name."""
    paper4, paper3 = digit_ppo.parse(["--preset", "paper4"]), digit_ppo.parse(["--preset", "paper3"])
    assert paper4.train.policy.std_fraction == 0.05 and paper3.train.policy.std_fraction == 0.1
    assert paper4.tsid_w_height == 10.0 and paper3.tsid_w_height == 0.0
    assert dataclasses.replace(paper4, tsid_w_height=0.0, train=dataclasses.replace(
        paper4.train, policy=paper3.train.policy, log=paper3.train.log)) == paper3
    cfg = dataclasses.replace(_digit_cfg(tmp_path, 1), tsid_w_height=10.0)
    task_space_ppo.main("digit", cfg)
    recipe = json.loads((tmp_path / "recipe.json").read_text())
    assert recipe["train_env"]["tsid"]["w_height"] == recipe["eval_env"]["tsid"]["w_height"] == 10.0
    from tsl_rl.experiment import training_env_overrides  # noqa: PLC0415

    ck = next((tmp_path / "checkpoints").glob("iter_*.pt"))
    assert training_env_overrides(ck) == {"tsid": {"w_height": 10.0}}
    from envs import EnvFactory  # noqa: PLC0415
    from tsl_rl.experiment import run_policy  # noqa: PLC0415

    # an evaluation that sets another TSID field (evaluate_policy.py --compiled-qp) keeps the weight
    _, env, _ = run_policy(ck, "", 1, 900_001, env_factory=EnvFactory, episode_steps=1, tsid={"compiled_qp": "proxqp"})
    assert env.cfg.tsid.w_height == 10.0 and env.cfg.tsid.compiled_qp == "proxqp"
    for bad in (-1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="tsid_w_height must be a finite weight > 0"):
            task_space_ppo.main("digit", dataclasses.replace(cfg, tsid_w_height=bad))
    with pytest.raises(ValueError, match="tsid_w_height=10.0 is a TSID setting; env 'digit_e2e'"):
        task_space_ppo.main("digit", dataclasses.replace(cfg, env="digit_e2e"))


def test_digit_ppo_takes_the_compiled_qp_solver(tmp_path):
    """--compiled-qp proxqp trains on ProxQP (recorded in recipe.json, as every run before
    2026-12-22 used); the end-to-end env, which has no TSID, refuses it by name."""
    cli = digit_ppo.parse(["--preset", "smoke", "--compiled-qp", "proxqp"])
    cfg = dataclasses.replace(cli, train=_digit_cfg(tmp_path, 1).train)
    task_space_ppo.main("digit", cfg)
    recipe = json.loads((tmp_path / "recipe.json").read_text())
    assert recipe["train_env"]["tsid"]["compiled_qp"] == recipe["eval_env"]["tsid"]["compiled_qp"] == "proxqp"
    e2e = dataclasses.replace(cfg, env="digit_e2e")
    with pytest.raises(ValueError, match="compiled_qp='proxqp' is a TSID setting; env 'digit_e2e'"):
        task_space_ppo.main("digit", e2e)


def test_digit_ppo_trains_the_end_to_end_baseline(tmp_path):
    """`recipes/digit_ppo.py --env digit_e2e`: the same PPO, collector and SWEEP evaluation on
    Digit's joint-PD env (20 motor targets, 55-d observation)."""
    cli = digit_ppo.parse(["--preset", "smoke", "--env", "digit_e2e"])
    cfg = dataclasses.replace(cli, train=_digit_cfg(tmp_path, 1).train)
    m = task_space_ppo.main("digit", cfg)
    assert m["iteration"] == 1 and (tmp_path / "eval.csv").read_text().count("\n") == 2
    recipe = json.loads((tmp_path / "recipe.json").read_text())
    assert recipe["env"] == "digit_e2e" and len(recipe["train_env"]["reward_weights"]) == 4


def test_digit_ppo_resume_continues_exactly(tmp_path):
    log = dict(checkpoint_every=1, eval_every=0)
    full = task_space_ppo.main("digit", _digit_cfg(tmp_path / "full", 3, **log))
    task_space_ppo.main("digit", _digit_cfg(tmp_path / "cut", 2, **log))
    cut = dataclasses.replace(_digit_cfg(tmp_path / "cut", 3, **log), resume=str(tmp_path / "cut"))
    resumed = task_space_ppo.main("digit", cut)
    assert resumed["iteration"] == 3
    for k in ("loss_objective", "loss_critic", "reward_mean", "kl_approx"):
        assert resumed[k] == full[k], (k, resumed[k], full[k])


def test_digit_ppo_quick_preset_runs_start_to_finish(tmp_path):
    """README's main-job command, `python recipes/digit_ppo.py --preset quick` (W&B offline)."""
    import subprocess  # noqa: PLC0415
    import time  # noqa: PLC0415

    root = Path(__file__).resolve().parents[1]
    t0 = time.time()
    res = subprocess.run([sys.executable, "recipes/digit_ppo.py", "--preset", "quick", "--train.log.run-dir",
                          str(tmp_path), "--train.log.no-progress"], cwd=root, capture_output=True, timeout=600)
    assert res.returncode == 0, res.stderr.decode()[-2000:]
    assert time.time() - t0 < 300
    assert (tmp_path / "eval.csv").read_text().count("\n") == 2
    assert list((tmp_path / "wandb").glob("offline-run-*"))


def test_gym_ppo_smoke(tmp_path):
    cfg = gym_ppo.Config(num_envs=2)
    cfg.train = dataclasses.replace(cfg.train, iterations=2, steps_per_iter=20,
                                    log=dataclasses.replace(cfg.train.log, run_dir=str(tmp_path), progress=False,
                                                            eval_every=2))
    m = gym_ppo.main(cfg)
    assert m["iteration"] == 2 and "eval/return" in m


def test_end_to_end_trains_with_the_same_recipe(tmp_path):
    cfg = task_space_ppo.presets("walker2d")["smoke"]
    cfg = dataclasses.replace(cfg, env="walker2d_e2e", train=dataclasses.replace(
        cfg.train, log=dataclasses.replace(cfg.train.log, run_dir=str(tmp_path))))
    m = task_space_ppo.main("walker2d", cfg, {"kp": (50.0,) * 6})
    assert m["iteration"] == 2 and "reward_terms/r_joint" in m and "speed_abs_err" in m
    recipe = json.loads((tmp_path / "recipe.json").read_text())
    assert recipe["env"] == "walker2d_e2e" and recipe["train_env"]["kp"] == [50.0] * 6
    with pytest.raises(ValueError, match="not a rabbit env"):
        task_space_ppo.main("rabbit", dataclasses.replace(cfg, env="walker2d_e2e"))


def test_fig_sample_efficiency_smoke(tmp_path):
    import fig_sample_efficiency as fig  # noqa: PLC0415

    cfg = fig.Config(mode="run", seeds=(0, 1), iterations=2, num_worlds=2, steps_per_iter=20, eval_every=1,
                     runs_root=tmp_path / "runs", out=tmp_path / "out", wandb=False)
    out = fig.main(cfg)
    assert {(r["method"], r["seed"]) for r in out["rows"]} == {(m, s) for m in fig.METHODS for s in (0, 1)}
    # rows: 4 seeds, 2 means, the ratio and the verdict
    assert all(r["samples"] in (40, 80) for r in out["rows"]) and len(out["reach"]) == 4 + 2 + 2
    assert (tmp_path / "out" / "sample_efficiency_rabbit.png").stat().st_size > 1000
    # a second run finds every run complete and trains nothing
    before = (tmp_path / "runs" / "rabbit_end_to_end_s1" / "metrics.csv").read_text()
    fig.main(cfg)
    assert (tmp_path / "runs" / "rabbit_end_to_end_s1" / "metrics.csv").read_text() == before
    tuned = fig.main(dataclasses.replace(cfg, mode="tune", tune_iterations=1))["tuning"]
    planar = set(fig.SETTINGS) - set(fig.SETTING_ROBOTS)
    assert {r["setting"] for r in tuned} == set(fig.settings_for("rabbit")) == planar
    with pytest.raises(ValueError, match="e2e_setting"):
        fig.Config(e2e_setting="nope")
    with pytest.raises(ValueError, match="is for robots \\('digit',\\), not 'rabbit'"):
        fig.Config(tune_settings=("residual_kp_x4_std_0.02_per_speed",))


def test_sample_efficiency_rank_reads_tuning_runs_without_training(tmp_path):
    """--mode rank: the tuning runs there are (tune's <robot>_tune_<setting> dirs or the committed
    <setting> dirs), ranked by the last SWEEP evaluation's falls, then penalized RMSE (fall-free)
    or training episode length (longer first)."""
    import fig_sample_efficiency as fig  # noqa: PLC0415

    runs = tmp_path / "tune"
    # speed_weighted: 1 fall with short episodes ranks above 2 falls with long ones (ordering by
    # episode length alone among falling settings would put it last)
    for name, falls, rmse, length in (("rabbit_tune_default", 2, 0.50, 90.0), ("kp_x2", 0, 0.40, 10.0),
                                      ("residual", 0, 0.30, 5.0), ("std_0.05", 2, 0.45, 120.0),
                                      ("speed_weighted", 1, 0.60, 3.0)):
        (runs / name).mkdir(parents=True)
        (runs / name / "eval.csv").write_text(f"iteration,frames,falls,speed_rmse_penalized,return\n"
                                              f"5,100,5,0.6,1\n10,200,{falls},{rmse},30\n")
        (runs / name / "metrics.csv").write_text("iteration,episode_length\n" + "".join(
            f"{k},{length}\n" for k in range(1, 11)))
    table = fig.main(fig.Config(mode="rank", runs_root=runs, out=tmp_path / "out", wandb=False))["tuning"]
    assert [r["setting"] for r in table] == ["residual", "kp_x2", "speed_weighted", "std_0.05", "default"]
    assert (tmp_path / "out" / "tuning_rabbit.csv").is_file() and table[0]["samples"] == 200
    with pytest.raises(FileNotFoundError, match="no tuning run"):
        fig.main(fig.Config(mode="rank", runs_root=tmp_path / "none", out=tmp_path / "out", wandb=False))


def test_fig_sample_efficiency_runs_for_digit(tmp_path):
    """Digit's rows: the TSID task-space env against digit_e2e with the same PPO and evaluation
    (2 x 256 LSTMs, slopes 0-10 deg for both), and the stiffer-PD tuning setting."""
    import fig_sample_efficiency as fig  # noqa: PLC0415

    cfg = fig.Config(mode="run", robot="digit", seeds=(0,), iterations=1, num_worlds=2, steps_per_iter=6,
                     eval_every=1, eval_worlds=1, runs_root=tmp_path / "runs", out=tmp_path / "out", wandb=False)
    out = fig.main(cfg)
    assert {(r["method"], r["seed"]) for r in out["rows"]} == {(m, 0) for m in fig.METHODS}
    assert (tmp_path / "out" / "sample_efficiency_digit.png").stat().st_size > 1000
    for method, env in (("task_space", "digit"), ("end_to_end", "digit_e2e")):
        recipe = json.loads((tmp_path / "runs" / f"digit_{method}_s0" / "recipe.json").read_text())
        assert recipe["env"] == env and recipe["recipe"]["train"]["policy"]["hidden"] == 256
        assert recipe["train_env"]["slope_range_deg"] == [0.0, 10.0]
    kw, _ = fig._e2e_overrides("digit", "kp_x2")
    assert len(kw["kp"]) == 20 and kw["kp"][3] == pytest.approx(2 * fig.default_gains(fig.load_model("digit")[0])[0][3])
    with pytest.raises(ValueError, match="robot must be one of"):
        fig.Config(robot="cassie")


def test_fig_rl_comparison_smoke(tmp_path):
    import fig_rl_comparison as fig  # noqa: PLC0415

    cfg = task_space_ppo.presets("rabbit")["smoke"]
    cfg = dataclasses.replace(cfg, env="rabbit_e2e", train=dataclasses.replace(
        cfg.train, iterations=1, log=dataclasses.replace(cfg.train.log, run_dir=str(tmp_path / "e2e"))))
    task_space_ppo.main("rabbit", cfg)
    ck = next((tmp_path / "e2e" / "checkpoints").glob("iter_*.pt"))
    out = fig.main(fig.Config(robot="rabbit", e2e_checkpoints=(ck, ck), worlds=1, out=tmp_path / "out",
                              wandb=False))
    hl = [r for r in out["table"] if r["method"] == "task_space"]
    assert [r["v_cmd"] for r in hl] == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert hl[0]["falls"] == 0 and all(r["rmse"] < 0.2 for r in hl)  # the committed HL policy tracks
    e2e = [r for r in out["table"] if r["method"] == "end_to_end"]
    assert e2e[0]["checkpoints"] == 2 and e2e[0]["worlds"] == 2
    png = tmp_path / "out" / "rl_comparison_rabbit.png"
    assert png.stat().st_size > 1000
    # --replot redraws from the two CSVs alone, with the same table
    png.unlink()
    again = fig.main(fig.Config(robot="rabbit", e2e_checkpoints=(tmp_path / "gone.pt",), out=tmp_path / "out",
                                wandb=False, replot=True))
    assert png.stat().st_size > 1000
    rmse = [r["rmse"] for r in out["table"]]
    assert [r["rmse"] for r in again["table"]] == pytest.approx(rmse, rel=1e-5, nan_ok=True)
    with pytest.raises(FileNotFoundError, match="run the comparison first"):
        fig.main(fig.Config(robot="rabbit", out=tmp_path / "none", wandb=False, replot=True))


@pytest.fixture(scope="module")
def digit_smoke_checkpoints(tmp_path_factory):
    """1-iteration smoke policies of digit (TSID) and digit_e2e (they fall: the figure recipes must
    report that, not fail)."""
    root, cks = tmp_path_factory.mktemp("digit_smoke"), {}
    for env in ("digit", "digit_e2e"):
        cfg = dataclasses.replace(digit_ppo.parse(["--preset", "smoke", "--env", env]),
                                  train=_digit_cfg(root / env, 1).train)
        task_space_ppo.main("digit", cfg)
        cks[env] = next((root / env / "checkpoints").glob("iter_*.pt"))
    return cks


def test_fig_slope_grid_runs_for_digit(digit_smoke_checkpoints, tmp_path):
    """Digit's grid adds the lateral command axis: rows and cells carry v_y^d and the v_y RMSE."""
    import fig_slope_grid as fig  # noqa: PLC0415

    out = fig.main(fig.Config(robot="digit", checkpoint=digit_smoke_checkpoints["digit"], speeds=(0.5,),
                              speeds_y=(0.0, 0.25), slopes=(0.0,), episodes=1, seconds=1.0, settle_s=0.3,
                              out=tmp_path, wandb=False))
    assert {(c["v_x_d"], c["v_y_d"]) for c in out["cells"]} == {(0.5, 0.0), (0.5, 0.25)}
    assert all("rmse_vy" in r for r in out["rows"]) and "rmse_vy_mean" in out["summary"]
    assert (tmp_path / "slope_grid_digit.png").stat().st_size > 1000
    with pytest.raises(ValueError, match="speeds_y"):
        fig.Config(robot="rabbit", speeds_y=(0.3,))


def test_fig_force_push_and_alip_comparison_run_for_digit(digit_smoke_checkpoints, tmp_path):
    """The push map and the HL-vs-ALIP comparison take Digit checkpoints (the ALIP side is the 3D
    planner: tsl_rl.planners.alip_planner_for dispatches on the env's alip_parameters(); L_CoM is |L| there)."""
    import fig_alip_comparison as alip_fig  # noqa: PLC0415
    import fig_force_push as push_fig  # noqa: PLC0415

    ck = digit_smoke_checkpoints["digit"]
    out = push_fig.main(push_fig.Config(robot="digit", checkpoint=ck, forces=(0.0, 40.0), durations=(0.15,),
                                        phases=(0.5,), repeats=1, out=tmp_path, wandb=False))
    assert len(out["rows"]) == 2 and {r["force_n"] for r in out["rows"]} == {0.0, 40.0}
    assert (tmp_path / "force_push_digit.png").stat().st_size > 1000
    out = alip_fig.main(alip_fig.Config(robots=("digit",), checkpoints=(ck,), worlds=1, seconds=2.0, out=tmp_path,
                                        wandb=False))
    alip = next(r for r in out["table"] if r["controller"] == "ALIP")
    assert alip["falls"] == 0 and alip["L_com_abs_mean_slow"] > 0  # the 3D ALIP planner walks the 2 s


def test_evaluate_policy_runs_for_digit(digit_smoke_checkpoints, tmp_path):
    """recipes/evaluate_policy.py on a Digit checkpoint (its gait table has no stance slip)."""
    import evaluate_policy  # noqa: PLC0415

    out = evaluate_policy.main(evaluate_policy.Config(checkpoint=digit_smoke_checkpoints["digit"], robot="digit",
                                                      worlds=1, out=tmp_path, name="digit"))
    assert out["falls"] in (0, 1) and (tmp_path / "digit.csv").is_file() and (tmp_path / "digit_gait.csv").is_file()
    evaluate_policy.main(evaluate_policy.Config(checkpoint=digit_smoke_checkpoints["digit"], worlds=1, out=tmp_path,
                                                name="stairs", profile="STAIRS", settle_steps=50))
    rows = (tmp_path / "stairs.csv").read_text().splitlines()
    assert len(rows) == 1 + 500 and rows[-1].split(",")[1] == "1.00000"  # 15 s, ending on the 1 m/s stair
    import json  # noqa: PLC0415

    summary = json.loads((tmp_path / "stairs_summary.json").read_text())
    assert summary["profile"] == "STAIRS" and summary["settle_steps"] == 50 and len(summary["fell_per_world"]) == 1
    # an end-to-end checkpoint too (before 2026-12-22 it raised: EndToEndConfig has no gait); no gait table
    e2e = evaluate_policy.main(evaluate_policy.Config(checkpoint=digit_smoke_checkpoints["digit_e2e"], worlds=1,
                                                      out=tmp_path, name="e2e"))
    assert (tmp_path / "e2e.csv").is_file() and not (tmp_path / "e2e_gait.csv").exists()
    assert e2e["falls"] in (0, 1) and np.isnan(e2e["gait/step_length_mean_m"])
    header, first = (tmp_path / "e2e.csv").read_text().splitlines()[:2]
    assert header.endswith(",a19") and first.split(",")[1] == "0.50000"  # 20 motor targets; SWEEP starts at 0.5
    # its tracking is the env's v_avg against v_des (an end-to-end observation holds joint states)
    assert e2e["speed_rmse_per_world"][0] > 0


def test_fig_rl_comparison_runs_for_digit(digit_smoke_checkpoints, tmp_path):
    """The same figure for Digit: digit (TSID) against digit_e2e checkpoints."""
    import fig_rl_comparison as fig  # noqa: PLC0415

    cks = digit_smoke_checkpoints
    out = fig.main(fig.Config(robot="digit", hl_checkpoints=(cks["digit"],), e2e_checkpoints=(cks["digit_e2e"],),
                              worlds=1, out=tmp_path / "out", wandb=False))
    assert {r["method"] for r in out["table"]} == {"task_space", "end_to_end"}
    assert [r["v_cmd"] for r in out["table"] if r["method"] == "end_to_end"] == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert (tmp_path / "out" / "rl_comparison_digit.png").stat().st_size > 1000


def test_wandb_workspace_plots_only_logged_keys(tmp_path):
    """Every key of the committed dashboard definition is logged by a short task-space run and a
    short end-to-end run (train/<metrics.csv column>, eval/<eval.csv column>), and the workspace
    builds offline."""
    import csv  # noqa: PLC0415

    from tsl_rl import dashboard  # noqa: PLC0415

    logged = set()
    for env in ("", "rabbit_e2e"):
        cfg = task_space_ppo.presets("rabbit")["smoke"]
        run = tmp_path / (env or "hl")
        cfg = dataclasses.replace(cfg, env=env, train=dataclasses.replace(
            cfg.train, log=dataclasses.replace(cfg.train.log, run_dir=str(run))))
        task_space_ppo.main("rabbit", cfg)
        for prefix, name in (("train", "metrics.csv"), ("eval", "eval.csv")):
            with (run / name).open() as f:
                logged |= {f"{prefix}/{k}" for k in next(csv.reader(f))}
    defn = dashboard.load_definition()
    keys = dashboard.metric_keys(defn)
    assert keys <= logged, keys - logged
    # the media and table panels show what the planar recipe's eval_fn logs (train._log_rich: eval/<name>)
    import inspect  # noqa: PLC0415

    src = inspect.getsource(task_space_ppo.main)
    rich = {f"eval/{k.split('/', 1)[1]}" for k in re.findall(r'out\["((?:video|table)/[a-z0-9_]+)"\]', src)}
    assert dashboard.metric_keys(defn, "media") | dashboard.metric_keys(defn, "table") == rich == {
        "eval/eval_world0", "eval/eval"}
    pytest.importorskip("wandb_workspaces")
    view = dashboard.build_workspace(defn, "someone", "tsl-rl")._to_model()
    assert len(view.model_dump_json()) > 1000


def test_randomized_training_preset_logs_its_dynamics(tmp_path):
    assert task_space_ppo.presets("rabbit")["randomized"].randomize
    cfg = dataclasses.replace(task_space_ppo.presets("rabbit")["smoke"], randomize=True)
    cfg = dataclasses.replace(cfg, train=dataclasses.replace(
        cfg.train, log=dataclasses.replace(cfg.train.log, run_dir=str(tmp_path))))
    m = task_space_ppo.main("rabbit", cfg)
    assert m["info/dr_mass_scale"] != 1.0  # logged per iteration (mean over the batch)
    recipe = json.loads((tmp_path / "recipe.json").read_text())
    assert recipe["train_env"]["randomization"]["enabled"] and not recipe["eval_env"]["randomization"]["enabled"]


def test_offline_wandb_run_holds_scalars_tables_and_video(tmp_path):
    """A short training with W&B on (offline): the run directory holds the scalars (history), the
    eval table and, where an OpenGL backend exists, the eval video (also kept as a GIF)."""
    cfg = task_space_ppo.presets("rabbit")["smoke"]
    cfg = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, log=dataclasses.replace(
        cfg.train.log, run_dir=str(tmp_path), wandb=True)))
    task_space_ppo.main("rabbit", cfg)
    run = next((tmp_path / "wandb").glob("offline-run-*"))
    history = next(run.glob("*.wandb")).read_bytes()  # the records `wandb sync` uploads
    for key in (b"train/reward_mean", b"train/reward_terms/r_vx", b"eval/speed_rmse", b"eval/falls"):
        assert key in history, key
    tables = list((run / "files" / "media" / "table" / "eval").glob("eval_*.table.json"))
    assert tables and json.loads(tables[0].read_text())["columns"][:3] == ["world", "return", "fell"]
    from play import RenderingUnavailable, make_renderer  # noqa: PLC0415

    try:
        make_renderer(__import__("mujoco").MjModel.from_xml_string("<mujoco/>"), 8, 8).close()
    except RenderingUnavailable:
        pytest.skip("no OpenGL backend: the eval video is skipped (scalars and tables checked)")
    assert list((tmp_path / "videos").glob("eval_world0_*.gif"))
    assert list((run / "files" / "media" / "videos" / "eval").glob("eval_world0_*.gif"))


@pytest.mark.parametrize("robot", ["rabbit", "walker2d"])
def test_flat_preset_is_the_recipe_of_the_committed_planar_run(robot):
    """`<robot>_ppo.py flat --train.seed 2` reproduces results/<robot>_ppo's settings: every
    TrainConfig key but the run dir, logging and the allow-list, and every recipe field."""
    from tsl_rl.train import config_to_dict  # noqa: PLC0415

    root = Path(__file__).resolve().parents[1] / "results" / f"{robot}_ppo"
    committed = json.loads((root / "recipe.json").read_text())["recipe"]
    cfg = task_space_ppo.presets(robot)["flat"]
    cfg = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, seed=2))
    mine = config_to_dict(cfg)
    for key in ("num_worlds", "eval_worlds", "slope_max_deg", "speed_reward_scale", "speed_resample_prob",
                "eval_seed"):
        assert mine[key] == committed[key], key
    for key in ("seed", "steps_per_iter", "threads", "learner_threads"):
        assert mine["train"][key] == committed["train"][key], key
    for part in ("ppo", "policy"):  # keys added since (e.g. the lr schedule) default to off
        old = committed["train"][part]
        assert {k: mine["train"][part][k] for k in old} == old, part
    assert mine["train"]["ppo"]["lr_final"] == 0.0  # constant lr, as the committed runs


def test_flat_anneal_preset_is_the_committed_walker2d_anneal_run():
    """`walker2d_ppo.py flat_anneal --train.seed 2` has results/walker2d_ppo_anneal's TrainConfig
    (the run continued `flat` seed 2 from iteration 735 with a decaying lr), and up to iteration
    735 it is `flat`: the same config but the iteration count and the lr schedule, which starts
    after 735."""
    from tsl_rl.train import config_to_dict  # noqa: PLC0415

    root = Path(__file__).resolve().parents[1] / "results" / "walker2d_ppo_anneal"
    committed = json.loads((root / "config.json").read_text())
    table = task_space_ppo.presets("walker2d")
    cfg = table["flat_anneal"]
    mine = config_to_dict(dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, seed=2)))["train"]
    for key in ("seed", "iterations", "steps_per_iter", "threads", "learner_threads"):
        assert mine[key] == committed[key], key
    for part in ("ppo", "policy"):
        assert {k: mine[part][k] for k in committed[part]} == committed[part], part
    flat = config_to_dict(table["flat"])
    anneal = config_to_dict(cfg)
    assert {k: v for k, v in anneal.items() if k != "train"} == {k: v for k, v in flat.items() if k != "train"}
    assert {**anneal["train"]["ppo"], "lr_final": 0.0, "lr_anneal_start": 0} == flat["train"]["ppo"]


def test_gym_ppo_presets_parse_like_the_other_recipes():
    """gym_ppo.py takes --preset NAME or the positional NAME like every training recipe, the
    default being `pendulum` (the recorded Pendulum budget); an unknown name is refused by name."""
    assert gym_ppo.parse([]).env_id == "Pendulum-v1" and gym_ppo.parse([]).train.iterations == 150
    for argv in (["--preset", "hopper", "--train.seed", "3"], ["hopper", "--train.seed", "3"]):
        cfg = gym_ppo.parse(argv)
        assert (cfg.env_id, cfg.train.iterations, cfg.train.seed) == ("Hopper-v5", 500, 3)
    assert gym_ppo.parse(["--env-id", "InvertedPendulum-v5"]).env_id == "InvertedPendulum-v5"
    with pytest.raises(SystemExit, match="unknown preset 'cartpole'"):
        gym_ppo.parse(["--preset", "cartpole"])


def test_gym_ppo_trains_a_gymnasium_mujoco_task_and_refuses_discrete_actions(tmp_path):
    """Hopper-v5 (float64 observations, the gymnasium[mujoco] extra) trains; CartPole's discrete
    actions are a clear error, not an AttributeError on CategoricalBox.low."""
    cfg = gym_ppo.Config(env_id="Hopper-v5", num_envs=2)
    cfg.train = dataclasses.replace(cfg.train, iterations=2, steps_per_iter=30,
                                    log=dataclasses.replace(cfg.train.log, run_dir=str(tmp_path / "hopper"),
                                                            progress=False, eval_every=2))
    m = gym_ppo.main(cfg)
    assert m["iteration"] == 2 and np.isfinite(m["loss_critic"]) and "eval/return" in m
    cfg = dataclasses.replace(cfg, env_id="CartPole-v1")
    cfg.train = dataclasses.replace(cfg.train, log=dataclasses.replace(cfg.train.log, run_dir=str(tmp_path / "cp")))
    with pytest.raises(ValueError, match="CartPole-v1: action space .* not supported"):
        gym_ppo.main(cfg)


def test_periodic_evaluation_ground_and_flat_training_fraction(tmp_path):
    """Config.eval_slope_deg puts the periodic SWEEP evaluation on that ground whatever the training
    slopes (Digit's 'paper' run evaluated on its drawn uphill slopes and never saw its flat-ground
    falls), and slope_flat_prob reaches the training env; both are recorded in recipe.json. The
    'paper2' preset evaluates on flat ground and trains a quarter of its episodes there."""
    cfg = task_space_ppo.presets("rabbit")["smoke"]
    train = dataclasses.replace(cfg.train, iterations=1,
                                log=dataclasses.replace(cfg.train.log, run_dir=str(tmp_path), eval_every=1))
    cfg = dataclasses.replace(cfg, slope_max_deg=10.0, slope_flat_prob=0.25, eval_slope_deg=0.0, train=train)
    task_space_ppo.main("rabbit", cfg)
    recipe = json.loads((tmp_path / "recipe.json").read_text())
    assert recipe["train_env"]["slope_range_deg"] == [0.0, 10.0] and recipe["train_env"]["slope_flat_prob"] == 0.25
    assert recipe["eval_env"]["slope_range_deg"] == [0.0, 0.0] and recipe["eval_env"]["slope_flat_prob"] == 0.0
    paper2 = digit_ppo.parse(["--preset", "paper2"])
    paper = digit_ppo.parse(["--preset", "paper"])
    assert (paper2.slope_flat_prob, paper2.eval_slope_deg, paper2.speed_reward_scale) == (0.25, 0.0, 0.5)
    assert (paper.slope_flat_prob, paper.eval_slope_deg) == (0.0, None)  # the seed-1 run's recipe, unchanged
    assert paper2.train.iterations * paper2.train.steps_per_iter * 36 <= 10_000_000
    same = ("num_worlds", "eval_worlds", "slope_min_deg", "slope_max_deg", "speed_resample_prob", "speed_ramp_prob")
    assert all(getattr(paper2, k) == getattr(paper, k) for k in same) and paper2.train.ppo == paper.train.ppo


def test_slope_push_preset_trains_with_pushes_and_evaluates_unpushed_on_flat_ground(tmp_path):
    """'slope_push' is 'slope_w1' plus random training pushes and a flat periodic evaluation; the
    pushes reach the training env only (recipe.json's train_env has them, eval_env has none)."""
    push, w1 = task_space_ppo.presets("rabbit")["slope_push"], task_space_ppo.presets("rabbit")["slope_w1"]
    assert (push.push_prob, push.push_force_range, push.push_duration_s, push.eval_slope_deg) == \
        (0.01, (-60.0, 60.0), (0.1, 1.0), 0.0)
    same = ("slope_min_deg", "slope_max_deg", "speed_reward_scale", "speed_resample_prob", "num_worlds")
    assert all(getattr(push, k) == getattr(w1, k) for k in same) and push.train.ppo == w1.train.ppo
    cfg = task_space_ppo.presets("rabbit")["smoke"]
    train = dataclasses.replace(cfg.train, iterations=1, log=dataclasses.replace(cfg.train.log, run_dir=str(tmp_path)))
    cfg = dataclasses.replace(cfg, push_prob=0.05, push_force_range=(-30.0, 30.0), train=train)
    task_space_ppo.main("rabbit", cfg)
    recipe = json.loads((tmp_path / "recipe.json").read_text())
    assert recipe["train_env"]["push_prob"] == 0.05 and recipe["train_env"]["push_force_range"] == [-30.0, 30.0]
    assert recipe["eval_env"]["push_prob"] == 0.0


def test_robust_preset_is_slope_push_with_the_height_following_the_slope(tmp_path):
    """'robust' is 'slope_push' with GaitConfig.height_follows_slope, which reaches the training
    and the evaluation env (recipe.json) and so every evaluation of the checkpoint."""
    from tsl_rl.experiment import training_env_overrides  # noqa: PLC0415

    for robot in ("rabbit", "walker2d"):
        table = task_space_ppo.presets(robot)
        robust, push = table["robust"], table["slope_push"]
        assert robust.height_follows_slope and not push.height_follows_slope
        assert dataclasses.replace(robust, height_follows_slope=False, train=dataclasses.replace(
            robust.train, log=push.train.log)) == push
    cfg = task_space_ppo.presets("rabbit")["smoke"]
    train = dataclasses.replace(cfg.train, iterations=1, log=dataclasses.replace(cfg.train.log, run_dir=str(tmp_path)))
    task_space_ppo.main("rabbit", dataclasses.replace(cfg, height_follows_slope=True, train=train))
    recipe = json.loads((tmp_path / "recipe.json").read_text())
    for env in ("train_env", "eval_env"):
        assert recipe[env]["gait"]["height_follows_slope"] is True
    ck = next((tmp_path / "checkpoints").glob("iter_*.pt"))
    assert training_env_overrides(ck) == {"gait": {"height_follows_slope": True}}


def test_robust2_preset_is_robust_with_width_half_and_the_push_grids_range():
    """'robust2' is 'robust' with the speed-reward width 0.5 m/s and training pushes spanning the
    push grid (-80..60 N, 0.15-3 s) at half the start rate; nothing else differs."""
    for robot in ("rabbit", "walker2d"):
        table = task_space_ppo.presets(robot)
        robust, robust2 = table["robust"], table["robust2"]
        assert robust2.train.log.run_dir == f"runs/{robot}_robust2"
        assert (robust2.speed_reward_scale, robust2.push_prob, robust2.push_force_range, robust2.push_duration_s) == (
            0.5, 0.005, (-80.0, 60.0), (0.15, 3.0))
        assert dataclasses.replace(robust2, speed_reward_scale=1.0, push_prob=0.01, push_force_range=(-60.0, 60.0),
                                   push_duration_s=(0.1, 1.0), train=dataclasses.replace(
                                       robust2.train, log=robust.train.log)) == robust


def test_robust3_preset_is_robust2_with_twice_the_push_rate_and_no_push_under_half_a_second():
    for robot in ("rabbit", "walker2d"):
        table = task_space_ppo.presets(robot)
        robust2, robust3 = table["robust2"], table["robust3"]
        assert robust3.train.log.run_dir == f"runs/{robot}_robust3"
        pushes = (robust3.push_prob, robust3.push_force_range, robust3.push_duration_s)
        assert pushes == (0.01, (-80.0, 60.0), (0.5, 3.0))
        assert dataclasses.replace(robust3, push_prob=0.005, push_duration_s=(0.15, 3.0), train=dataclasses.replace(
            robust3.train, log=robust2.train.log)) == robust2


def test_sample_efficiency_reach_table_first_sustained_means_ratio_and_hl_budget(tmp_path):
    """reach_table: per seed the first passing evaluation and the one after which all pass; per
    method the mean over the seeds that reached it (and how many did); the end-to-end / task-space
    ratio. hl_budget: where the task-space seeds' mean settled RMSE stays <= 0.2 with no fall.
    Explicit run dirs (task_space_runs) stand for the method's seeds, read from config.json."""
    import fig_sample_efficiency as fig  # noqa: PLC0415

    def evals(method, seed, series):
        return [{"method": method, "seed": seed, "iteration": 10 * (k + 1), "samples": 1000 * (k + 1),
                 "falls": f, "speed_rmse_penalized": 0.5, "speed_rmse_settled": s} for k, (f, s) in enumerate(series)]

    rows = (evals("task_space", 1, [(1, 0.4), (0, 0.25), (0, 0.15), (1, 0.3), (0, 0.18), (0, 0.12)])
            + evals("task_space", 2, [(0, 0.3), (0, 0.19), (0, 0.19), (0, 0.22), (0, 0.19), (0, 0.19)])
            + evals("end_to_end", 1, [(1, 0.5), (1, 0.5), (0, 0.35), (0, 0.28), (0, 0.25), (0, 0.21)]))
    reach = {(r["method"], r["seed"]): r for r in fig.reach_table(rows)}
    s1 = reach[("task_space", 1)]
    assert (s1["no_fall"], s1["no_fall_sustained"]) == (2000, 5000)
    assert (s1["settled_0.2"], s1["settled_0.2_sustained"]) == (3000, 5000)
    s2 = reach[("task_space", 2)]
    assert (s2["settled_0.2"], s2["settled_0.2_sustained"], s2["settled_0.15"]) == (2000, 5000, "")
    mean = reach[("task_space", "mean")]
    assert (mean["settled_0.2"], mean["settled_0.2_n"], mean["settled_0.15"], mean["settled_0.15_n"]) == \
        (2500, "2/2", 3000, "1/2")
    ratio = reach[("end_to_end / task_space", "ratio")]
    assert ratio["no_fall"] == round(3000 / 1500, 2)  # both seeds of both methods reached it
    # end to end never reached settled 0.2 in its 6000 samples: more than 6000 / 2500
    assert ratio["settled_0.2"] == ">2.40"
    # task-space seed 2 never reached settled 0.15 (counted at its 6000), end to end did not either
    assert ratio["settled_0.15"] == ""
    verdict = reach[("task space >= 5x fewer samples", "verdict")]
    assert (verdict["no_fall"], verdict["settled_0.2"], verdict["settled_0.15"]) == \
        ("does not hold", "not shown", "unknown")
    verdicts = [fig.ratio_verdict(*r) for r in (("=", 5.0), ("=", 4.9), (">", 5.0), (">", 4.996), (">", 1.2),
                                                 ("<", 4.0), ("<", 6.0), ("", float("nan")))]
    # 4.996 prints as ">5.00" but is below 5: the verdict is from the unrounded value
    assert verdicts == ["holds", "does not hold", "holds", "not shown", "not shown", "does not hold", "unknown",
                        "unknown"]
    e2e = [{"samples_run": 9000, "settled_0.3": 4000}]
    ts = [{"samples_run": 9000, "settled_0.3": 1000}, {"samples_run": 9000, "settled_0.3": ""}]
    assert fig.ratio_of(e2e, ts, "settled_0.3") == ("<", 0.8)  # task space's mean is at least 5000
    assert fig.ratio_of([], ts, "settled_0.3")[0] == ""
    budget = fig.hl_budget(rows)
    # means over the two seeds: falls at 1000 and 4000; settled 0.22 / 0.17 / 0.26 / 0.185 / 0.155
    assert budget == {"seeds": 2, "threshold": 0.2, "reached": True, "samples": 5000}
    assert fig.hl_budget(rows, threshold=0.1) == {"seeds": 2, "threshold": 0.1, "reached": False, "samples": 6000}
    # a run dir passed explicitly: its seed is its config.json's
    run = tmp_path / "hl_run"
    run.mkdir()
    (run / "config.json").write_text(json.dumps({"seed": 7}))
    (run / "eval.csv").write_text("iteration,frames,falls\n")
    cfg = fig.Config(mode="plot", task_space_runs=(run,), seeds=(0,), runs_root=tmp_path / "runs")
    e2e = tmp_path / "runs" / "rabbit_end_to_end_s0"
    assert fig.method_runs(cfg) == [("task_space", 7, run), ("end_to_end", 0, e2e)]
    with pytest.raises(ValueError, match="is not a run dir"):
        fig.Config(end_to_end_runs=(tmp_path / "nothing",))
