"""Paper figure "Comparison of sample efficiency": the task-space HL policy (TaskSpaceEnv + FL)
against the end-to-end joint-PD baseline (EndToEndEnv), same PPO code, collector, budget and
evaluation, several seeds each.

    python recipes/fig_sample_efficiency.py --mode tune --robot rabbit     # baseline tuning sweep
    python recipes/fig_sample_efficiency.py --mode run --robot rabbit --e2e-setting <best>
    python recipes/fig_sample_efficiency.py --mode plot --robot rabbit     # figure from the runs only
    python recipes/fig_sample_efficiency.py --mode run --robot digit --num-worlds 8   # Digit: TSID vs digit_e2e
    python recipes/fig_sample_efficiency.py --mode plot --robot digit \
        --task-space-runs runs/digit_paper2_s1 runs/digit_paper2_s2 ...   # the HL preset's own runs

`tune` trains the end-to-end env once per SETTINGS entry for `tune_iterations` (seed 0) and ranks
the settings by their last SWEEP evaluation (<out>/tuning_<robot>.csv; `rank` ranks the runs
there are without training, e.g. `--mode rank --robot digit --runs-root
results/fig_sample_efficiency/digit_tune`).
`run` trains (or resumes, or skips when complete) both methods for every seed, then plots. Every
run uses the PPO settings of the committed task-space runs (gamma 0.95, lr 5e-4, sigma_v 0.5 m/s,
command resampling 0.02 per step); evaluation every `eval_every` iterations on the SWEEP speed
profile (-1..1 m/s), 5 worlds seeded apart from training, deterministic policy. Outputs:
<out>/sample_efficiency_<robot>.csv (one row per run x evaluation), ..._reach.csv (samples each
run needed to reach no fall and each RMSE threshold, first and sustained, the mean over seeds,
the end-to-end / task-space ratio or its bound, and whether >= 5x holds), ..._hl_budget.csv
(where the task-space seeds' mean settled RMSE stays <= 0.2 m/s without a fall) and
..._<robot>.png (metrics common to both methods: fall-penalized RMSE, settled RMSE and fall rate
on SWEEP, against samples and against wall time; mean and min-max over seeds; each env's own
reward is not comparable and is not plotted), logged to W&B. Digit runs use the paper's 2 x 256
LSTM and its training slopes (0-10 deg) for both methods (digit_ppo.py's default preset); the
planar robots 2 x 128 on flat ground.
"""

import csv
from dataclasses import asdict, dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import tyro  # noqa: E402
from task_space_ppo import Config as RunConfig  # noqa: E402
from task_space_ppo import main as train_main  # noqa: E402

from envs import make_config, robot_traits  # noqa: E402
from envs.robots import load_model  # noqa: E402
from envs.spatial_end_to_end import default_gains  # noqa: E402
from tsl_rl.io import atomic_write, atomic_write_text  # noqa: E402
from tsl_rl.policy import PolicyConfig  # noqa: E402
from tsl_rl.ppo import PPOConfig  # noqa: E402
from tsl_rl.report import log_figure_run  # noqa: E402
from tsl_rl.tables import write_table  # noqa: E402
from tsl_rl.train import LogConfig, TrainConfig  # noqa: E402

# end-to-end knobs of the tuning sweep: (env overrides, policy std as a fraction of the action range)
SETTINGS = {
    "default": ({}, 0.1),  # kp 100 (ankles 50), std 0.1 x 2 rad = 0.2 rad, Siekmann's weights
    "std_0.05": ({}, 0.05),  # std 0.1 rad (Siekmann: 0.13 rad)
    "kp_x2": ({"kp_scale": 2.0}, 0.1),  # stiffer PD
    "speed_weighted": ({"reward_weights": (0.2, 0.2, 0.6)}, 0.1),  # speed term carries 0.6
    # residual on the reference: targets = reference(phase) + action in +/- 0.5 rad, std 0.1 rad
    # (not Siekmann 2020's fixed offset; the zero action replays the reference gait)
    "residual": ({"action_residual": True, "action_half_range": 0.5}, 0.1),
    # the joint-tracking width 0.1 rad instead of 0.3: with 0.3 the nominal stand scores r_joint 0.92
    # against Digit's reference cycle, so standing still earned 0.78-0.98 of the per-step maximum
    # (results/digit_e2e_probe/diagnosis.md); with 0.1 it scores ~0.47
    "residual_joint_0.1": ({"action_residual": True, "action_half_range": 0.5, "sigma_joint": 0.1}, 0.1),
    # residual on stiffer servos (kp and kd x 4): the zero action's open-loop replay of Digit's
    # reference then stays up 279.5 of 300 HL steps instead of 36.6 (results/digit_e2e_probe/probe_pd_gains.txt)
    "residual_kp_x4": ({"action_residual": True, "action_half_range": 0.5, "kp_scale": 4.0}, 0.1),
    # the same with exploration std 0.02 rad: the first policies are then close to the replay that walks
    "residual_kp_x4_std_0.02": ({"action_residual": True, "action_half_range": 0.5, "kp_scale": 4.0}, 0.02),
    # the same on the reference's own conditions: flat ground, forward commands 0.5-1.0 m/s about its
    # 0.8 m/s, no lateral command (Digit): does a policy near the replay learn to step at all?
    "residual_kp_x4_std_0.02_flat_fwd": ({"action_residual": True, "action_half_range": 0.5, "kp_scale": 4.0,
                                          "slope_range_deg": (0.0, 0.0), "speed_range": (0.5, 1.0)}, 0.02),
    # flat, commands -0.3..1.0 m/s, one reference cycle per forward command (-0.3..0.8 m/s, blended in
    # the command: envs.reference_gait.ReferenceSet; faster commands keep the 0.8 cycle): the flat_fwd
    # policy walked its replay's 0.6 m/s at every command. The zero residual here walks -0.15 / 0.05 /
    # 0.22 / 0.40 / 0.60 m/s at -0.3 / 0 / 0.25 / 0.5 / >= 0.8 without a fall (a 1.0 m/s cycle's replay fell)
    # (Digit only, as every setting with reference_speeds: SETTING_ROBOTS; no lateral command)
    "residual_kp_x4_std_0.02_per_speed": ({"action_residual": True, "action_half_range": 0.5, "kp_scale": 4.0,
                                           "slope_range_deg": (0.0, 0.0), "speed_range": (-0.3, 1.0),
                                           "reference_speeds": (-0.3, 0.0, 0.25, 0.5, 0.8),
                                           "speed_range_y": (0.0, 0.0)}, 0.02),
    # the same with exploration std 0.05 rad: at 0.02 the policy stayed on its replay for 0.3M samples
    "residual_kp_x4_std_0.05_per_speed": ({"action_residual": True, "action_half_range": 0.5, "kp_scale": 4.0,
                                           "slope_range_deg": (0.0, 0.0), "speed_range": (-0.3, 1.0),
                                           "reference_speeds": (-0.3, 0.0, 0.25, 0.5, 0.8),
                                           "speed_range_y": (0.0, 0.0)}, 0.05),
}
# per_speed (std 0.05) on SWEEP's whole v_x range, -1..1 m/s, with a -0.5 m/s cycle added (the ALIP planner +
# TSID fall recording -0.6 m/s and faster backward; commands below -0.5 keep its cycle): trained on
# -0.3..1.0 m/s, a policy tracking perfectly inside that range and walking -0.3 m/s below it scores a
# settled SWEEP RMSE of 0.303 m/s (the periodic evaluation's settled steps: 24-26 per stair, 26 on
# the -1 m/s one), so even the 0.3 threshold was out of its reach
SETTINGS["residual_kp_x4_std_0.05_per_speed_pm1"] = (
    {**SETTINGS["residual_kp_x4_std_0.05_per_speed"][0], "speed_range": (-1.0, 1.0),
     "reference_speeds": (-0.5, -0.3, 0.0, 0.25, 0.5, 0.8)}, 0.05)
# pm1 with speed weighted above orientation (r_orient, r_joint, r_vx, r_vy) = (0.2, 0.2, 0.4, 0.2), as
# speed_weighted: on pm1's training reward (0.333, 0.222, 0.222, 0.222; speed width 0.5 m/s) its long run
# stopped tracking while its return rose, the actor scoring 0.04-0.07 per step below its own zero
# residual at -0.5 / 0.5 / 1.0 m/s on constant commands but falling less, with a level torso
# (results/fig_sample_efficiency/digit_e2e_pm1_s1/reward_terms_iter644.txt); here a 0.5 m/s error costs
# 0.4 x (1 - e^-1) = 0.25 per step instead of 0.14, and a level torso earns 0.6 of what it did
for _std in (0.05, 0.02):
    SETTINGS[f"residual_kp_x4_std_{_std}_per_speed_pm1_speed_0.6"] = (
        {**SETTINGS["residual_kp_x4_std_0.05_per_speed_pm1"][0], "reward_weights": (0.2, 0.2, 0.4, 0.2)}, _std)
# the same, and pm1 itself, with the reference's speed ramping to the command at 0.5 m/s^2
# (reference_speed_rate): pm1's zero residual fell in 4 of 5 periodic-evaluation SWEEP worlds, at the
# 0 -> -0.5 m/s step, where the reference switched cycles at once, and in none with the ramp; the
# speed-weighted tuning runs still fell in 4-5 of 5 at 0.3M samples
for _name in ("residual_kp_x4_std_0.05_per_speed_pm1", "residual_kp_x4_std_0.05_per_speed_pm1_speed_0.6",
              "residual_kp_x4_std_0.02_per_speed_pm1_speed_0.6"):
    SETTINGS[f"{_name}_ramp"] = ({**SETTINGS[_name][0], "reference_speed_rate": 0.5}, SETTINGS[_name][1])
# pm1_ramp with exploration std 0.01 rad: its zero residual never falls under the training commands,
# but with 0.02 / 0.05 rad of iid noise it falls 2.1 / 7.7 times per 1,000 HL steps
# (results/fig_sample_efficiency/digit_tune/residual_kp_x4_std_0.05_per_speed_pm1_ramp/noise_falls.txt)
SETTINGS["residual_kp_x4_std_0.01_per_speed_pm1_ramp"] = (
    SETTINGS["residual_kp_x4_std_0.05_per_speed_pm1_ramp"][0], 0.01)
# Digit's end-to-end reward has a lateral speed term too (r_orient, r_joint, r_vx, r_vy): the same
# 0.6 on speed, split 2:1 between v_x and v_y
ROBOT_SETTINGS = {"digit": {"speed_weighted": {"reward_weights": (0.2, 0.2, 0.4, 0.2)},
                            # flat_fwd is a setting for every robot; Digit's gets no lateral command
                            "residual_kp_x4_std_0.02_flat_fwd": {"speed_range_y": (0.0, 0.0)}}}
# settings that need per-robot data (per-speed reference cycles, only Digit's recorded): the robots that have it
SETTING_ROBOTS = {name: ("digit",) for name, (kw, _) in SETTINGS.items() if "reference_speeds" in kw}
METHODS = ("task_space", "end_to_end")
ROBOTS = ("rabbit", "walker2d", "digit")
# m/s: fall-penalized RMSE over the whole SWEEP (standing still scores 0.49; the 0.4 s average
# lags each command step, so even good policies stay near 0.2), and the settled RMSE (without the
# 0.75 s after each change; counted only at evaluations without a fall)
THRESHOLDS = {"speed_rmse_penalized": (0.4, 0.35, 0.3), "speed_rmse_settled": (0.3, 0.2, 0.15)}


@dataclass
class Config:
    """Sample-efficiency comparison."""

    mode: str = "run"  # tune | rank (the tuning runs there are, no training) | run | plot
    robot: str = "rabbit"  # rabbit | walker2d | digit
    seeds: tuple[int, ...] = (0, 1, 2)
    methods: tuple[str, ...] = METHODS  # run mode: which methods this process trains
    iterations: int = 120  # x (num_worlds x 300) samples: 120 x 9,600 = 1.15M
    tune_iterations: int = 24  # 0.23M samples per tuning run
    tune_settings: tuple[str, ...] = ()  # SETTINGS keys to tune; () = all
    num_worlds: int = 32
    steps_per_iter: int = 300
    eval_every: int = 5
    eval_worlds: int = 5
    e2e_setting: str = "default"  # a SETTINGS key
    runs_root: Path = Path("runs/sample_efficiency")
    # plot / run mode: run dirs that stand for a method's seeds instead of runs_root's
    # <robot>_<method>_s<seed> (each run's seed is its config.json's), e.g. the Digit HL preset's
    # runs (runs/digit_paper2_s1 ...): the figure then reads the runs the HL issue trained
    task_space_runs: tuple[Path, ...] = ()
    end_to_end_runs: tuple[Path, ...] = ()
    out: Path = Path("results/fig_sample_efficiency")
    wandb: bool = True

    def __post_init__(self):
        if self.robot not in ROBOTS:
            raise ValueError(f"robot must be one of {ROBOTS}, got {self.robot!r}")
        if self.mode not in ("tune", "rank", "run", "plot"):
            raise ValueError(f"mode must be tune, rank, run or plot, got {self.mode!r}")
        if unknown := [t for t in self.tune_settings if t not in SETTINGS]:
            raise ValueError(f"unknown tune_settings {unknown}; expected among {sorted(SETTINGS)}")
        if self.e2e_setting not in SETTINGS:
            raise ValueError(f"unknown e2e_setting {self.e2e_setting!r}; expected one of {sorted(SETTINGS)}")
        for s in {*self.tune_settings, self.e2e_setting} - set(settings_for(self.robot)):
            raise ValueError(f"setting {s!r} is for robots {SETTING_ROBOTS[s]}, not {self.robot!r}")
        if not self.seeds:
            raise ValueError("need at least one seed")
        if not set(self.methods) <= set(METHODS):
            raise ValueError(f"methods must be among {METHODS}, got {self.methods}")
        for field_name in ("task_space_runs", "end_to_end_runs"):
            for run in getattr(self, field_name):
                if not (Path(run) / "eval.csv").is_file() or not (Path(run) / "config.json").is_file():
                    raise ValueError(f"{field_name}: {run} is not a run dir (expected eval.csv and config.json in it)")


def settings_for(robot: str) -> list[str]:
    """The SETTINGS keys robot `robot` can train (all but those SETTING_ROBOTS limits to others)."""
    return [s for s in SETTINGS if robot in SETTING_ROBOTS.get(s, (robot,))]


def _e2e_overrides(robot: str, setting: str) -> tuple[dict, float]:
    env_kw, std = SETTINGS[setting]
    env_kw = {**env_kw, **ROBOT_SETTINGS.get(robot, {}).get(setting, {})}
    scale = env_kw.pop("kp_scale", 1.0)
    if scale != 1.0:
        base = make_config(f"{robot}_e2e")
        pd = base.joint_pd  # a 3D robot's: kp = () is default_gains of its model
        kp, kd = (pd.kp, pd.kd) if pd.kp else default_gains(load_model(base.robot)[0])
        env_kw.update(kp=tuple(scale * k for k in kp), kd=tuple(scale * k for k in kd))
    return env_kw, std


def train_one(cfg: Config, method: str, seed: int, run_dir: Path, iterations: int, setting: str = "default"):
    """Train (or resume, or skip if complete) one run of `method`."""
    env_kw, std = _e2e_overrides(cfg.robot, setting) if method == "end_to_end" else ({}, PolicyConfig().std_fraction)
    if method == "end_to_end":
        run_dir.mkdir(parents=True, exist_ok=True)
        atomic_write_text(run_dir / "e2e_setting.txt", setting + "\n")
    ckpts = sorted((run_dir / "checkpoints").glob("iter_*.pt"))
    done_iters = int(ckpts[-1].stem.split("_")[1]) if ckpts else 0
    if done_iters >= iterations:
        return
    tcfg = TrainConfig(seed=seed, iterations=iterations, steps_per_iter=cfg.steps_per_iter,
                       ppo=PPOConfig(gamma=0.95, lr=5e-4),
                       policy=PolicyConfig(std_fraction=std, hidden=robot_traits(cfg.robot).hidden),
                       log=LogConfig(run_dir=str(run_dir), eval_every=cfg.eval_every, progress=False,
                                     wandb=cfg.wandb, wandb_project="tsl-rl-sample-efficiency"))
    rcfg = RunConfig(train=tcfg, num_worlds=cfg.num_worlds, speed_reward_scale=0.5, speed_resample_prob=0.02,
                     eval_worlds=cfg.eval_worlds, slope_max_deg=robot_traits(cfg.robot).train_slopes_deg[1],
                     env=f"{cfg.robot}_e2e" if method == "end_to_end" else "",
                     resume="auto")  # continue a checkpointed run; restart one killed before its first
    train_main(cfg.robot, rcfg, env_kw)


def _read(path: Path) -> list[dict]:
    with path.open() as f:
        return [{k: float(v) for k, v in r.items() if v != ""} for r in csv.DictReader(f)]


def collect_rows(cfg: Config) -> list[dict]:
    """One row per (method, seed, evaluation) from the run directories."""
    rows = []
    steps = make_config(cfg.robot).episode.episode_steps
    for method, seed, run in method_runs(cfg):
        if not (run / "eval.csv").exists():
            continue
        wall = {int(m["iteration"]): m["wall_s"] for m in _read(run / "metrics.csv")}
        worlds = _eval_worlds(run, cfg.eval_worlds)
        for e in _read(run / "eval.csv"):
            it = int(e["iteration"])
            rows.append({"method": method, "seed": seed, "iteration": it, "samples": int(e["frames"]),
                         "wall_s": round(wall.get(it, np.nan), 1),
                         "normalized_return": e["return"] / steps, "falls": int(e["falls"]),
                         "fall_rate": int(e["falls"]) / worlds,
                         "speed_rmse_penalized": e.get("speed_rmse_penalized", np.nan),
                         "speed_rmse_settled": e.get("speed_rmse_settled", np.nan)})
    return rows


def method_runs(cfg: Config) -> list[tuple[str, int, Path]]:
    """(method, seed, run dir) of every run the figure reads: a method's explicit run dirs
    (task_space_runs / end_to_end_runs, seed from each config.json), else runs_root's
    <robot>_<method>_s<seed> for cfg.seeds."""
    import json  # noqa: PLC0415

    out = []
    for method in METHODS:
        explicit = getattr(cfg, f"{method}_runs")
        if explicit:
            out += [(method, int(json.loads((Path(r) / "config.json").read_text())["seed"]), Path(r)) for r in explicit]
        else:
            out += [(method, seed, cfg.runs_root / f"{cfg.robot}_{method}_s{seed}") for seed in cfg.seeds]
    return out


def _eval_worlds(run: Path, default: int) -> int:
    """The periodic evaluation's worlds of a run (its recipe.json), else `default`."""
    import json  # noqa: PLC0415

    recipe = run / "recipe.json"
    if recipe.is_file():
        return int(json.loads(recipe.read_text()).get("recipe", {}).get("eval_worlds", default))
    return default


def _first_and_sustained(rs: list[dict], passes) -> tuple:
    """Samples at the first evaluation of rs (sorted by samples) that passes, and at the one from
    which every later evaluation passes ("" where there is none: the last one fails)."""
    ok = [bool(passes(r)) for r in rs]
    first = next((r["samples"] for r, o in zip(rs, ok, strict=True) if o), "")
    k = len(ok)
    while k > 0 and ok[k - 1]:
        k -= 1
    return first, (rs[k]["samples"] if k < len(rs) else "")


def reach_table(rows: list[dict]) -> list[dict]:
    """Per method and seed, the samples to reach each criterion: no fall; fall-penalized RMSE at or
    below each THRESHOLDS entry; settled RMSE at or below each entry in an evaluation without a
    fall. Each as the first passing evaluation (`<criterion>`) and as the evaluation after which
    every later one passes (`<criterion>_sustained`); "" = not reached within the run. Then one
    row per method with the mean over the seeds that reached it (seed "mean", with `<criterion>_n`
    the number of seeds that did); one row "ratio", end to end / task space over all seeds with a
    seed that never reached it counted at its samples run (`ratio_of`: a number, or a bound ">x" /
    "<x"); one row "verdict", whether the task space needed >= FACTOR x fewer samples
    (`ratio_verdict`, from the unrounded ratio)."""
    crit = {"no_fall": lambda r: r["falls"] == 0}
    for key, ths in THRESHOLDS.items():
        for th in ths:
            if key == "speed_rmse_settled":
                crit[f"settled_{th}"] = lambda r, th=th: r["falls"] == 0 and r["speed_rmse_settled"] <= th
            else:
                crit[f"{key.removeprefix('speed_rmse_')}_{th}"] = lambda r, th=th, key=key: r[key] <= th
    out, means, seeds = [], {}, {}
    for method in METHODS:
        per_seed = []
        for seed in sorted({r["seed"] for r in rows if r["method"] == method}):
            rs = sorted((r for r in rows if r["method"] == method and r["seed"] == seed), key=lambda r: r["samples"])
            no_fall = [r for r in rs if r["falls"] == 0]
            row = {"method": method, "seed": seed, "samples_run": rs[-1]["samples"],
                   "best_penalized": round(min(r["speed_rmse_penalized"] for r in rs), 4),
                   "best_settled_no_fall": round(min(r["speed_rmse_settled"] for r in no_fall), 4) if no_fall else ""}
            for name, passes in crit.items():
                row[name], row[f"{name}_sustained"] = _first_and_sustained(rs, passes)
            per_seed.append(row)
        out += per_seed
        seeds[method] = per_seed
        if not per_seed:
            continue
        mean = {"method": method, "seed": "mean", "samples_run": int(np.mean([r["samples_run"] for r in per_seed]))}
        for name in crit:
            for col in (name, f"{name}_sustained"):
                hit = [r[col] for r in per_seed if r[col] != ""]
                mean[col] = int(np.mean(hit)) if hit else ""
                mean[f"{col}_n"] = f"{len(hit)}/{len(per_seed)}"
        means[method] = mean
        out.append(mean)
    if len(means) == 2:
        ratio = {"method": "end_to_end / task_space", "seed": "ratio"}
        verdict = {"method": f"task space >= {FACTOR:g}x fewer samples", "seed": "verdict"}
        for col in [c for c in means["task_space"] if c not in ("method", "seed") and not c.endswith("_n")]:
            rel, value = ratio_of(seeds["end_to_end"], seeds["task_space"], col)
            ratio[col] = "" if not rel else round(value, 2) if rel == "=" else f"{rel}{value:.2f}"
            verdict[col] = ratio_verdict(rel, value) if col != "samples_run" else ""
        out += [ratio, verdict]
    return out


FACTOR = 5.0  # the claim "Digit sample efficiency" tests: >= 5x fewer samples to equal tracking


def ratio_of(e2e: list[dict], ts: list[dict], col: str) -> tuple[str, float]:
    """(relation, value): end-to-end / task-space samples to reach criterion `col`, from each
    method's seed rows (`samples_run`, and `col` = "" where the seed never reached it), as the
    ratio of the two methods' means over all their seeds. Every seed of both reached it: ("=", the
    ratio). A seed that never reached it needed more than its `samples_run`; counted at that, its
    method's mean is a lower bound, so (">", x) when only end-to-end seeds missed it, ("<", x)
    when only task-space seeds did, ("", nan) when both did or a method has no seeds."""
    if not e2e or not ts:
        return "", float("nan")

    def mean(rows):
        reached = [r[col] != "" for r in rows]
        samples = [r[col] if ok else r["samples_run"] for r, ok in zip(rows, reached, strict=True)]
        return float(np.mean(samples)), all(reached)

    (a, a_all), (b, b_all) = mean(e2e), mean(ts)
    if b == 0 or not (a_all or b_all):
        return "", float("nan")
    return ("=" if a_all and b_all else ">" if b_all else "<"), a / b


def ratio_verdict(rel: str, value: float) -> str:
    """Whether the task space needed >= FACTOR x fewer samples, from one unrounded `ratio_of`:
    "holds"; "does not hold"; "not shown" (some end-to-end seeds never reached it, and counting
    them at their samples run gives less than FACTOR: their runs stopped too early to tell);
    "unknown" (no ratio, or task-space seeds missed it and the bound says nothing)."""
    if rel == "=":
        return "holds" if value >= FACTOR else "does not hold"
    if rel == ">":
        return "holds" if value >= FACTOR else "not shown"
    if rel == "<":
        return "does not hold" if value <= FACTOR else "unknown"
    return "unknown"


def hl_budget(rows: list[dict], threshold: float = 0.2) -> dict:
    """The HL budget of "Digit sample efficiency": the samples from which the task-space seeds'
    mean settled SWEEP RMSE stays at or below `threshold` with no fall in any seed, over the
    evaluations every seed has (aligned by iteration); else the samples of the last evaluation
    all seeds have (reached False)."""
    ts = [r for r in rows if r["method"] == "task_space"]
    seeds = sorted({r["seed"] for r in ts})
    if not seeds:
        return {"seeds": 0, "reached": False, "samples": ""}
    by_it = {}
    for r in ts:
        by_it.setdefault(r["iteration"], {})[r["seed"]] = r
    common = [it for it in sorted(by_it) if len(by_it[it]) == len(seeds)]
    if not common:
        return {"seeds": len(seeds), "reached": False, "samples": ""}
    evals = [{"samples": int(np.mean([r["samples"] for r in by_it[it].values()])),
              "falls": sum(r["falls"] for r in by_it[it].values()),
              "speed_rmse_settled": float(np.mean([r["speed_rmse_settled"] for r in by_it[it].values()]))}
             for it in common]
    _, sustained = _first_and_sustained(evals, lambda e: e["falls"] == 0 and e["speed_rmse_settled"] <= threshold)
    return {"seeds": len(seeds), "threshold": threshold, "reached": sustained != "",
            "samples": sustained if sustained != "" else evals[-1]["samples"]}


# the panels: metrics common to both methods (each env's own reward is not: it is left out)
PANELS = (("speed_rmse_penalized", "fall-penalized SWEEP RMSE", "RMSE [m/s] (after a fall: v = 0)"),
          ("speed_rmse_settled", "settled SWEEP RMSE (evaluations without a fall)", "RMSE [m/s]"),
          ("fall_rate", "fall rate on SWEEP", "worlds that fell / evaluation worlds"))


def plot(cfg: Config, rows: list[dict], path: Path, setting: str) -> None:
    """2 x 3: the common metrics (PANELS: fall-penalized RMSE, settled RMSE of evaluations without a
    fall, fall rate) against samples (top) and wall time (bottom). Thin lines: seeds; thick: mean
    over the seeds that reached that evaluation; band: their min-max."""
    fig, axes = plt.subplots(2, 3, figsize=(17, 8.5))
    colors = {"task_space": "tab:blue", "end_to_end": "tab:red"}
    panels = [(axes[r, c], key, xkey) for r, xkey in enumerate(("samples", "wall_s"))
              for c, (key, _, _) in enumerate(PANELS)]
    for method in METHODS:
        rs = [r for r in rows if r["method"] == method]
        seeds = sorted({r["seed"] for r in rs})
        longest = max((r["samples"] for r in rs), default=0)
        n_full = sum(1 for s in seeds if max(r["samples"] for r in rs if r["seed"] == s) >= longest)
        label = (f"{method} ({len(seeds)} seed{'s' if len(seeds) > 1 else ''}"
                 + ("" if n_full == len(seeds) else f", {n_full} to the end") + ")")
        for ax, key, xkey in panels:
            by_it = {}
            for s in seeds:
                pts = sorted((r["iteration"], r[xkey], r[key] if key != "speed_rmse_settled" or r["falls"] == 0
                              else np.nan) for r in rs if r["seed"] == s)
                scale = 1e6 if xkey == "samples" else 60.0
                ax.plot([p[1] / scale for p in pts], [p[2] for p in pts], color=colors[method], lw=0.7, alpha=0.5)
                for it, x, y in pts:
                    by_it.setdefault(it, []).append((x / scale, y))
            its = sorted(by_it)
            x = np.array([np.mean([p[0] for p in by_it[i]]) for i in its])
            y = [np.array([p[1] for p in by_it[i]], dtype=float) for i in its]
            mean = np.array([np.nanmean(v) if np.isfinite(v).any() else np.nan for v in y])
            lo = np.array([np.nanmin(v) if np.isfinite(v).any() else np.nan for v in y])
            hi = np.array([np.nanmax(v) if np.isfinite(v).any() else np.nan for v in y])
            ax.plot(x, mean, color=colors[method], lw=2, label=label)
            ax.fill_between(x, lo, hi, color=colors[method], alpha=0.15)
    for c, (_, title, ylabel) in enumerate(PANELS):
        axes[0, c].set(xlabel="samples [M]", ylabel=ylabel, title=title)
        axes[1, c].set(xlabel="wall time [min] (this machine, runs sharing 2 vCPUs)", ylabel=ylabel,
                       title=f"{title}, against wall time")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    axes[0, 0].legend()
    ll = robot_traits(cfg.robot).low_level
    fig.suptitle(f"{cfg.robot}: sample efficiency, task-space HL ({ll}) vs end-to-end joint PD (setting '{setting}')")
    fig.tight_layout()
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    plt.close(fig)


def tune(cfg: Config) -> list[dict]:
    """Train each SETTINGS entry (seed 0) for tune_iterations, then rank them (`rank`)."""
    for setting in cfg.tune_settings or settings_for(cfg.robot):
        train_one(cfg, "end_to_end", 0, cfg.runs_root / f"{cfg.robot}_tune_{setting}", cfg.tune_iterations, setting)
    return rank(cfg)


def tune_run_dir(cfg: Config, setting: str) -> Path:
    """A tuning run's dir: tune's <runs_root>/<robot>_tune_<setting>, or <runs_root>/<setting>
    (the committed CSVs' layout, e.g. results/fig_sample_efficiency/digit_tune/<setting>)."""
    own = cfg.runs_root / f"{cfg.robot}_tune_{setting}"
    return own if own.is_dir() or not (cfg.runs_root / setting).is_dir() else cfg.runs_root / setting


def rank(cfg: Config) -> list[dict]:
    """Rank the tuning runs (tune_settings, or every setting of the robot whose run dir has an
    eval.csv; a <setting> dir carries no robot name, so runs_root must hold this robot's runs) by their
    last SWEEP evaluation: fewer falls first; among fall-free ones the lower fall-penalized RMSE,
    among the others the longer mean training episode over the last 3 iterations (a policy that
    still falls must first learn to stay up, and its penalized RMSE is then about the
    standing-still 0.49 m/s whatever it does; a run without episode lengths last). Writes
    <out>/tuning_<robot>.csv; `--mode rank` reads runs only."""
    settings = cfg.tune_settings or [s for s in settings_for(cfg.robot)
                                     if (tune_run_dir(cfg, s) / "eval.csv").is_file()]
    if not settings:
        raise FileNotFoundError(f"no tuning run of {cfg.robot} under {cfg.runs_root}; run with --mode tune first")
    table = []
    for setting in settings:
        run = tune_run_dir(cfg, setting)
        if not (run / "eval.csv").is_file():
            raise FileNotFoundError(f"tuning run {run} has no eval.csv; run it with --mode tune")
        last = _read(run / "eval.csv")[-1]
        lengths = [m["episode_length"] for m in _read(run / "metrics.csv")[-3:] if "episode_length" in m]
        table.append({"setting": setting, "overrides": str(_e2e_overrides(cfg.robot, setting)),
                      "samples": int(last["frames"]),
                      "speed_rmse_penalized": round(last["speed_rmse_penalized"], 4), "falls": int(last["falls"]),
                      "normalized_return": round(last["return"] / make_config(cfg.robot).episode.episode_steps, 4),
                      "train_episode_length": round(float(np.mean(lengths)), 1) if lengths else np.nan})
    def key(r):
        length = r["train_episode_length"] if np.isfinite(r["train_episode_length"]) else -np.inf  # none: last
        return r["falls"], r["speed_rmse_penalized"] if r["falls"] == 0 else -length

    table.sort(key=key)
    write_table(cfg.out / f"tuning_{cfg.robot}.csv", table)
    print("\n".join(str(r) for r in table))
    return table


def main(cfg: Config) -> dict:
    cfg.out.mkdir(parents=True, exist_ok=True)
    if cfg.mode in ("tune", "rank"):
        return {"tuning": tune(cfg) if cfg.mode == "tune" else rank(cfg)}
    if cfg.mode == "run":
        for method, seed, run in method_runs(cfg):
            if method in cfg.methods and not getattr(cfg, f"{method}_runs"):  # explicit run dirs are only read
                train_one(cfg, method, seed, run, cfg.iterations, cfg.e2e_setting)
    rows = collect_rows(cfg)
    if not rows:
        raise FileNotFoundError(f"no runs under {cfg.runs_root} for {cfg.robot}; run with --mode run first")
    stem = cfg.out / f"sample_efficiency_{cfg.robot}"
    write_table(stem.with_suffix(".csv"), rows)
    reach = reach_table(rows)
    write_table(Path(f"{stem}_reach.csv"), reach)
    budget = hl_budget(rows)
    write_table(Path(f"{stem}_hl_budget.csv"), [budget])
    marks = {(run / "e2e_setting.txt").read_text().strip() for method, _, run in method_runs(cfg)
             if method == "end_to_end" and (run / "e2e_setting.txt").is_file()}
    setting = ", ".join(sorted(marks)) or cfg.e2e_setting
    atomic_write_text(Path(f"{stem}_e2e_setting.txt"), setting + "\n")  # the setting the figure names
    plot(cfg, rows, stem.with_suffix(".png"), setting)
    print("\n".join(str(r) for r in reach))
    if cfg.wandb:
        log_figure_run(f"sample_efficiency_{cfg.robot}", {k: str(v) for k, v in asdict(cfg).items()}, {},
                       {"sample_efficiency": stem.with_suffix(".png")},
                       {"runs": stem.with_suffix(".csv"), "reach": Path(f"{stem}_reach.csv")})
    return {"rows": rows, "reach": reach, "hl_budget": budget}


if __name__ == "__main__":
    main(tyro.cli(Config, description=__doc__))
