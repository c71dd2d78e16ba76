"""Shared pieces of the task-space PPO recipes (rabbit_ppo.py, walker2d_ppo.py): config, presets
and main. Trains the HL policy from scratch (no ALIP residual, no warm start) on the FL
task-space env, evaluating on the SWEEP speed profile with seeds never used for training."""

import dataclasses
import math
import os
from dataclasses import dataclass, field

import mujoco
import numpy as np
import tyro

import envs
from envs import EnvFactory
from envs.randomization import RandomizationConfig
from envs.scenarios import SWEEP
from tsl_rl.evaluate import evaluate_policy
from tsl_rl.experiment import merge_overrides, preset_argv
from tsl_rl.ppo import PPOConfig
from tsl_rl.train import LogConfig, TrainConfig, TrainingEnvFactory, config_to_dict, train


@dataclass
class Config:
    """Task-space PPO run."""

    train: TrainConfig = field(default_factory=TrainConfig)
    num_worlds: int = 32  # worlds per batched env (per worker)
    eval_worlds: int = 5  # evaluation worlds (initial states), deterministic policy
    slope_max_deg: float = 0.0  # deg, upper end of the training slopes (one per episode, uniform)
    slope_min_deg: float = 0.0  # deg, lower end of the training slopes; negative = downhill
    slope_flat_prob: float = 0.0  # fraction of the training episodes on flat ground instead of a drawn slope
    # deg, the ground of the periodic SWEEP evaluation; None = the training slopes (one drawn per world)
    eval_slope_deg: float | None = None
    speed_reward_scale: float = 1.0  # m/s, width of the speed reward exp(-(e / scale)^2) (paper: 1)
    # weights of the reward terms (r_vx, r_vy, r_Lcom, r_a), training and evaluation; () = the env's,
    # the paper's (planar 0.6 / 0 / 0.2 / 0.2, Digit 0.3 / 0.3 / 0.2 / 0.2)
    reward_weights: tuple[float, ...] = ()
    speed_resample_prob: float = 0.01  # training: per-HL-step probability of a new speed command
    speed_ramp_prob: float = 0.0  # training: fraction of the new commands reached by a 0.5-2 s linear ramp
    eval_seed: int = 900_001  # env seed of the eval worlds; training uses seed * 100003 + iteration
    resume: str = ""  # RUN_DIR to continue exactly, or "auto": continue train.log.run_dir if it holds a checkpoint
    # registered env to train; "" = the recipe's robot (TaskSpaceEnv), "<robot>_e2e" = the end-to-end
    # joint-PD baseline with the same PPO, collector and evaluation
    env: str = ""
    randomize: bool = False  # train under domain randomization (envs/randomization.py defaults); eval stays nominal
    push_prob: float = 0.0  # training pushes (envs.config.Pushes; never in the evaluation): per HL step, 0 = off
    push_force_range: tuple[float, float] = (0.0, 0.0)  # N, F_x of the training pushes
    push_duration_s: tuple[float, float] = (0.1, 1.0)  # s, duration of the training pushes
    # Digit's compiled TSID QP solver ("eiquadprog" or "proxqp", TSIDConfig.compiled_qp); "" = the default
    compiled_qp: str = ""
    # Digit's first stance leg at every reset ("left", "right" or "random", SpatialConfig.first_stance;
    # training and evaluation); "" = the env's default (left)
    first_stance: str = ""
    # Digit on a slope: start with the torso upright and the feet flat on the ground
    # (SpatialConfig.upright_start; training and evaluation); False = the env's default
    upright_start: bool = False
    # on a slope: the base height reference above the ground under the base, not above the stance
    # contact (GaitConfig.height_follows_slope; training and evaluation); False = the env's default
    height_follows_slope: bool = False
    # Digit's TSID weight of the base-height task (TSIDConfig.w_height; training and evaluation);
    # 0 = the env's default (1, as the swing task's)
    tsid_w_height: float = 0.0
    eval_video: bool = True  # W&B video of eval world 0 (offscreen MuJoCo; skipped without an OpenGL backend)


class EvalVideo:
    """TorchRL rollout callback rendering eval world 0 every other HL step (offscreen). The
    renderer is made once, and only with an offscreen backend (MUJOCO_GL egl / osmesa) or a
    display: without one, GLFW's failed initialisation, repeated at a later evaluation, aborted
    the process (libc++abi recursive initialization). `frames` stays empty when there is none."""

    def __init__(self, base_env, height: int = 240, width: int = 320):
        from play import RenderingUnavailable, make_renderer  # noqa: PLC0415

        self.env, self.frames, self.k, self.renderer = base_env, [], 0, None
        if os.environ.get("MUJOCO_GL") in ("egl", "osmesa") or os.environ.get("DISPLAY"):
            try:
                self.renderer = make_renderer(base_env.model, height, width)
            except RenderingUnavailable:
                self.renderer = None
        self.cam = mujoco.MjvCamera()
        self.cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        w0 = base_env.worlds[0]
        self.cam.trackbodyid = w0.base_body
        self.cam.distance, self.cam.azimuth, self.cam.elevation = 3.0, 90.0, -10.0

    def start(self):
        """Forget the last evaluation's frames; returns self (the callback)."""
        self.frames, self.k = [], 0
        return self

    def __call__(self, env, td):
        if self.renderer is not None and self.k % 2 == 0:
            self.renderer.update_scene(self.env.worlds[0].d, camera=self.cam)
            self.frames.append(self.renderer.render().copy())
        self.k += 1


# The recipe of every committed planar run (results/rabbit_ppo, results/walker2d_ppo): gamma 0.95,
# lr 5e-4, speed-reward width 0.5 m/s, speed resampling 0.02 per HL step, 32 worlds x 300 steps.
PLANAR_PPO = PPOConfig(gamma=0.95, lr=5e-4)
# Iterations of the slope preset: the committed flat runs settled by 525 (Rabbit) / 798 (Walker2D).
SLOPE_ITERATIONS = {"rabbit": 550, "walker2d": 800}


PRESET_HELP = {
    "default": "the library defaults (gamma 0.99, lr 3e-4, reward width 1.0), flat ground",
    "randomized": "'default' under domain randomization",
    "flat": "the recipe of the committed flat-ground runs (gamma 0.95, lr 5e-4, width 0.5, resample 0.02)",
    "flat_anneal": "'flat' to iteration 885 with the lr falling linearly from 5e-4 after iteration 735 to 5e-5 "
                   "(results/walker2d_ppo_anneal: Walker2D seed 2)",
    "slope": "'flat' on slopes drawn per episode from -20..20 deg (the paper's planar test range)",
    "slope_w1": "'slope' with the paper's speed-reward width, 1 m/s",
    "slope_push": "'slope_w1' with random training pushes (F_x in -60..60 N for 0.1-1 s, 0.01 per HL step) "
                  "and the periodic evaluation on flat ground",
    "robust": "'slope_push' with the base height held above the ground under the base, not above the stance "
              "contact (GaitConfig.height_follows_slope)",
    "robust2": "'robust' with the speed-reward width 0.5 m/s and training pushes over the push grid's range "
               "(F_x -80..60 N for 0.15-3 s, 0.005 per HL step)",
    "robust3": "'robust2' with twice the push rate (0.01 per HL step) and pushes of 0.5-3 s",
    "smoke": "seconds, for tests",
}


def presets(robot: str) -> dict:
    """Named configs, PRESET_HELP says what each is (also in --help)."""
    def planar(name, **kw):
        iters = kw.pop("iterations", 1000)
        return Config(train=TrainConfig(iterations=iters, ppo=dataclasses.replace(PLANAR_PPO),
                                        log=LogConfig(run_dir=f"runs/{robot}_{name}")),
                      speed_reward_scale=kw.pop("speed_reward_scale", 0.5), speed_resample_prob=0.02, **kw)
    slope = dict(iterations=SLOPE_ITERATIONS.get(robot, 800), slope_min_deg=-20.0, slope_max_deg=20.0)
    return {
        "default": Config(train=TrainConfig(iterations=1000, log=LogConfig(run_dir=f"runs/{robot}_ppo"))),
        "randomized": Config(train=TrainConfig(iterations=1000, log=LogConfig(run_dir=f"runs/{robot}_ppo_dr")),
                             randomize=True),
        "flat": planar("flat"),
        # 'flat' for 735 iterations (the lr is constant until lr_anneal_start), then the decay
        "flat_anneal": dataclasses.replace(anneal := planar("flat_anneal", iterations=885), train=dataclasses.replace(
            anneal.train, ppo=dataclasses.replace(PLANAR_PPO, lr_final=5e-5, lr_anneal_start=735))),
        "slope": planar("slope", **slope),
        "slope_w1": planar("slope_w1", speed_reward_scale=1.0, **slope),
        # the committed slope runs' pushes survived 64-66 % (results/rabbit_slope): they never met one
        # in training. The forces and durations stay inside the push grid's (-80..60 N, 0.15-3 s), so
        # its strongest and longest pushes are still unseen
        "slope_push": planar("slope_push", speed_reward_scale=1.0, push_prob=0.01, push_force_range=(-60.0, 60.0),
                             push_duration_s=(0.1, 1.0), eval_slope_deg=0.0, **slope),
        # held above the stance contact, every touchdown on a slope steps the height reference and
        # carries the angular momentum over wrongly: the ALIP planner on Rabbit fell in 16 of 16
        # worlds at -10 deg and 8 of 16 at +10 deg (v_x -1..1 m/s), with the height following the
        # slope 5 and 0 (results/rabbit_slope/README.md)
        "robust": planar("robust", speed_reward_scale=1.0, push_prob=0.01, push_force_range=(-60.0, 60.0),
                         push_duration_s=(0.1, 1.0), eval_slope_deg=0.0, height_follows_slope=True, **slope),
        # Rabbit 'robust' seed 1 on held-out 424242 (results/rabbit_slope/robust_s1_seed424242): its
        # failed pushes are all beyond its training pushes (-80 N for >= 1 s, +-60 N for 2-3 s), and
        # on -15..-20 deg it runs downhill at 1.2-1.5 m/s for every v_d >= 0. At width 1 m/s a 1 m/s
        # speed error keeps exp(-1) = 0.37 of the speed reward, at 0.5 m/s exp(-4) = 0.02; width 0.5
        # also moves the reward's optimum at v_d 0.5 from 0.25 to 0.43 m/s (scripts/reward_speed_optimum.py).
        # Pushes as long as the grid's at half the start rate: about as much pushed time as 'robust'.
        # Both changes at once: which one matters is not measured
        "robust2": planar("robust2", speed_reward_scale=0.5, push_prob=0.005, push_force_range=(-80.0, 60.0),
                          push_duration_s=(0.15, 3.0), eval_slope_deg=0.0, height_follows_slope=True, **slope),
        # the three robust2 Rabbit seeds survive 76-80 % of the push grid (bound 95 %), all failing
        # -80 N for >= 1 s, -60 N for 2-3 s and +60 N; the ALIP planner, told the force or not,
        # holds 53-67 % (scripts/rabbit_slope/alip_push_falls.py): foot placement alone does not
        # hold them. robust2 starts about 1.2 pushes per 300-step episode, 0.12 of them at -60..-80 N
        # for >= 1 s; twice the rate with no push under 0.5 s starts about 1.9, 0.22 of them that
        # strong and long, and the pushed share of the time goes from about 21 % to 37 %
        "robust3": planar("robust3", speed_reward_scale=0.5, push_prob=0.01, push_force_range=(-80.0, 60.0),
                          push_duration_s=(0.5, 3.0), eval_slope_deg=0.0, height_follows_slope=True, **slope),
        "smoke": Config(train=TrainConfig(iterations=2, steps_per_iter=40, log=LogConfig(
            run_dir=f"runs/{robot}_smoke", eval_every=2, wandb=False, progress=False)),
            num_worlds=2),
    }


def preset_cli(robot: str, argv, description: str | None = None) -> Config:
    """The planar recipes' command line: a preset of presets(robot) (positional or --preset), then
    overrides of every Config field (--train.seed 1, --resume auto ...). `description` (the recipe's
    docstring) heads --help, and each preset's help is PRESET_HELP's line."""
    table = presets(robot)
    return tyro.extras.overridable_config_cli({k: (PRESET_HELP[k], v) for k, v in table.items()},
                                              args=preset_argv(argv, table), description=description)


def main(robot: str, cfg: Config, env_overrides: dict | None = None) -> dict:
    """Train `robot`'s HL policy (or, with cfg.env, another registered env of the same robot, such
    as its end-to-end baseline); env_overrides go to that env's config. Returns the last
    iteration's metrics."""
    name = cfg.env or robot
    if envs.make_config(name).robot != robot:
        raise ValueError(f"env {name!r} is not a {robot} env; expected {robot!r} or {robot + '_e2e'!r}")
    if cfg.slope_min_deg > cfg.slope_max_deg:
        raise ValueError(f"slope_min_deg {cfg.slope_min_deg} must be <= slope_max_deg {cfg.slope_max_deg}")
    # how episodes start and the slope's height reference are part of the env the policy learns, so
    # they join env_overrides: recipe.json keeps them, and every evaluation of the checkpoint runs
    # the same way (training_env_overrides). Only Digit's config has the start keys: another env
    # refuses them by name
    own = {k: v for k, v in (("first_stance", cfg.first_stance), ("upright_start", cfg.upright_start)) if v}
    if cfg.height_follows_slope:
        own["gait"] = {"height_follows_slope": True}
    if cfg.tsid_w_height:
        if not (math.isfinite(cfg.tsid_w_height) and cfg.tsid_w_height > 0):
            raise ValueError(f"tsid_w_height must be a finite weight > 0 (or 0: the env's default), "
                             f"got {cfg.tsid_w_height!r}")
        if not hasattr(envs.make_config(name), "tsid"):
            raise ValueError(f"tsid_w_height={cfg.tsid_w_height!r} is a TSID setting; env {name!r} has no TSID "
                             f"(expected a 3D task-space env)")
        own["tsid"] = {"w_height": float(cfg.tsid_w_height)}
    env_overrides = merge_overrides(own, env_overrides or {})  # the caller's entries win, key by key
    # env_overrides win over the recipe's slope range and reward width (e.g. a tuning setting's flat ground)
    env_kw = {"slope_range_deg": (cfg.slope_min_deg, cfg.slope_max_deg), "speed_reward_scale": cfg.speed_reward_scale,
              "slope_flat_prob": cfg.slope_flat_prob,
              **({"reward_weights": tuple(cfg.reward_weights)} if cfg.reward_weights else {}), **env_overrides}
    env_kw = merge_overrides(env_kw, envs.compiled_qp_overrides(name, cfg.compiled_qp))
    eval_kw = dict(env_kw)
    if cfg.eval_slope_deg is not None:
        eval_kw.update(slope_range_deg=(cfg.eval_slope_deg, cfg.eval_slope_deg), slope_flat_prob=0.0)
    train_kw = {"randomization": RandomizationConfig(enabled=True)} if cfg.randomize else {}
    train_kw.update(speed_resample_prob=cfg.speed_resample_prob, speed_ramp_prob=cfg.speed_ramp_prob,
                    push_prob=cfg.push_prob, push_force_range=cfg.push_force_range, push_duration_s=cfg.push_duration_s)
    env_fn = TrainingEnvFactory(EnvFactory(name, num_worlds=cfg.num_worlds, **env_kw, **train_kw), cfg.train.policy)
    eval_env = TrainingEnvFactory(EnvFactory(name, num_worlds=cfg.eval_worlds, speed_profile=SWEEP, **eval_kw),
                                  cfg.train.policy)()
    steps = eval_env.base_env.cfg.episode.episode_steps
    train_env_cfg = envs.make_config(name, num_worlds=cfg.num_worlds, **env_kw, **train_kw)
    # recipe.json (written by train once a resume's checkpoint is validated, and compared on resume)
    recipe = {"robot": robot, "env": name, "env_overrides": env_overrides or {}, "recipe": config_to_dict(cfg),
              "train_env": config_to_dict(train_env_cfg), "eval_env": config_to_dict(eval_env.base_env.cfg)}

    video_maker = EvalVideo(eval_env.base_env) if cfg.eval_video and cfg.train.log.wandb else None

    def eval_fn(actor):
        video = video_maker.start() if video_maker is not None else None
        r = evaluate_policy(eval_env, actor, steps, cfg.eval_seed, callback=video)
        out = {k: r[k] for k in ("speed_rmse", "speed_rmse_settled", "speed_rmse_penalized", "falls", "return")}
        out["table/eval"] = r["per_world"]  # one row per eval world (W&B table)
        if video is not None and video.frames:
            out["video/eval_world0"] = np.stack(video.frames)
        return out

    return train(cfg.train, env_fn, eval_fn, resume=cfg.resume or None, recipe=recipe, rank_eval=sweep_rank)


def sweep_rank(ev: dict) -> tuple[float, float]:
    """The order of periodic SWEEP evaluations that picks a run's best actor (<run_dir>/best_actor.pt):
    fewest falls, then the lowest fall-penalized RMSE."""
    return (float(ev["falls"]), float(ev["speed_rmse_penalized"]))
