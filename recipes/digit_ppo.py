"""Train Digit's HL policy from scratch: LSTM PPO (2 x 256 units, the paper's Digit size) over the
3D task-space env with the TSID low level (envs/spatial_env.py). The project's main job.

    python recipes/digit_ppo.py                                   # train here: multiprocess collector
                                                                  # sized to the cores, offline W&B,
                                                                  # progress bar, checkpoints
    python recipes/digit_ppo.py --preset quick                    # start to finish in a few minutes
    python recipes/digit_ppo.py --resume runs/digit_ppo           # continue a run exactly
    python recipes/digit_ppo.py --collector ray --ray-address auto --workers 32   # on a Ray cluster
    python recipes/digit_ppo.py --env digit_e2e                   # the end-to-end joint-PD baseline
    python recipes/digit_ppo.py --help                            # every field (tyro)

Training draws (v_x, v_y) from [-1.0, 1.5] x [-0.5, 0.5] m/s and slopes from [0, 10] deg (the
paper's ranges). Periodic evaluation runs the SWEEP v_x profile at v_y = 0 on the training slope
range (one slope per evaluation world, 0..10 deg, drawn from the evaluation seed, the same at every
evaluation) with seeds never used for training. One Digit world step costs 30 TSID solves; the compiled low level
(the default, tsl_rl/control/fast_tsid.py, with eiquadprog's QP solver; `--compiled-qp proxqp` takes
ProxQP's, which every run before 2026-12-22 used) collects ~300 samples/s per core on this machine
(bench/README.md), the Python reference (SpatialConfig low_level="python") ~50. Long runs belong
on a cluster (cluster/README.md). The shared config and main are recipes/task_space_ppo.py's.
"""

import argparse
import dataclasses
import os
import sys

import tyro
from task_space_ppo import Config, main

from envs import robot_traits
from tsl_rl.collect import CollectorConfig
from tsl_rl.policy import PolicyConfig
from tsl_rl.ppo import PPOConfig
from tsl_rl.train import LogConfig, TrainConfig

PRESETS = ("default", "paper", "paper2", "paper3", "paper4", "quick", "smoke")


def digit_preset(name: str) -> Config:
    """'default' (the long run, multiprocess over the cores), 'paper' (one recipe from the first
    iteration to the last, no mid-run changes: 600 iterations of full 300-step episodes, 36 worlds
    per iteration = 10,800 samples, 6.48M in all; commands redrawn with probability 0.02 per HL
    step, half of them reached by 0.5-2 s ramps; slopes 0-10 deg, the paper's reward width 1 m/s,
    2 x 256 LSTMs, gamma 0.95), 'paper2' ('paper' with a quarter of the episodes on flat
    ground, the periodic evaluation on flat ground, reward width 0.5 m/s, 900 iterations), 'paper3'
    ('paper2' with its slope episodes starting upright, the feet turned flat on the ground, instead
    of tilted with the ground, and the base height held above the ground under the base instead of
    above the stance contact), 'paper4' ('paper3' with half the exploration std, 0.05 of each
    action range, and the TSID's base-height weight 10 instead of 1), 'quick'
    (a few minutes: 2 iterations of 2 x 4 worlds x 30 HL steps, one evaluation episode) and 'smoke'
    (tests)."""
    if name not in PRESETS:
        raise ValueError(f"unknown preset {name!r}; expected one of {PRESETS}")
    policy = PolicyConfig(hidden=robot_traits("digit").hidden)  # the paper's 2 x 256 LSTMs (RobotTraits)
    cores = os.cpu_count() or 1
    if name == "default":
        return Config(train=TrainConfig(iterations=1000, steps_per_iter=150, policy=policy,
                                        collector=CollectorConfig(backend="multiprocess", workers=max(1, cores)),
                                        log=LogConfig(run_dir="runs/digit_ppo")),
                      num_worlds=8, eval_worlds=2, slope_max_deg=10.0)
    if name == "paper":
        workers = 2  # fixed, so that the batch (and the run) is the same on any machine
        # gamma 0.95, as every committed run (planar and the iteration-475 Digit run): at the library's
        # 0.99 the critic did not learn in 43 iterations (results/digit_ppo/README.md, critic diagnosis)
        # 600 iterations = 6.48M samples, the budget of the planar runs that tracked (5-7M samples;
        # results/training.md); nothing in the recipe depends on the iteration count (constant lr),
        # so a run extended with --train.iterations is the same run up to where it stopped
        return Config(train=TrainConfig(iterations=600, steps_per_iter=300, policy=policy, ppo=PPOConfig(gamma=0.95),
                                        collector=CollectorConfig(backend="multiprocess", workers=workers),
                                        log=LogConfig(run_dir="runs/digit_paper", eval_every=10)),
                      num_worlds=36 // workers, eval_worlds=5, slope_max_deg=10.0, speed_reward_scale=1.0,
                      speed_resample_prob=0.02, speed_ramp_prob=0.5)
    if name == "paper2":
        # 'paper' with what its seed 1 showed (results/digit_ppo/README.md): after 6.48M samples on
        # 0..10 deg drawn uniformly it ran away and fell on flat ground, which its periodic evaluation
        # (on the drawn uphill slopes) never saw, and it changed speed at 0.3 m/s per s on flat.
        # So: a quarter of the training episodes on flat ground (still the paper's 0..10 deg range),
        # the periodic SWEEP evaluation on flat ground (the acceptance's SWEEP), and the speed-reward
        # width of every committed planar run that tracked, 0.5 m/s (the paper's 1 m/s made the
        # slope-trained Rabbit 4x slower to follow a command: results/rabbit_slope). 900 iterations
        # = 9.72M samples, under the 10M-sample cap per seed of the acceptance criteria (results/digit_ppo/README.md).
        paper = digit_preset("paper")
        return dataclasses.replace(
            paper, train=dataclasses.replace(paper.train, iterations=900,
                                             log=dataclasses.replace(paper.train.log, run_dir="runs/digit_paper2")),
            slope_flat_prob=0.25, eval_slope_deg=0.0, speed_reward_scale=0.5)
    if name == "paper3":
        # 'paper2' with what its seed 1 showed from rest on slopes (results/digit_ppo/README.md, the
        # start on a slope): every reset tilted the whole standing robot with the ground, so on
        # +10 deg it began 0.2 m (H sin(alpha)) behind its soles, already falling backward, and the
        # policy's first steps were a recovery. Started upright instead (SpatialConfig.upright_start),
        # the iteration-460 actor of paper2 no longer falls at (0.5, +0.5) m/s on +10 deg (0 of 4
        # worlds against 3 of 4). Training and evaluation both start upright.
        # And the base height follows the slope (GaitConfig.height_follows_slope): held above the
        # stance contact, each touchdown on a slope carries the angular momentum over wrongly and
        # steps the height reference, so the ALIP planner with TSID fell at 1 m/s on +10 deg (4 of 4)
        # and on -10 deg; with it, none of 4 fall on either.
        paper2 = digit_preset("paper2")
        return dataclasses.replace(
            paper2, train=dataclasses.replace(paper2.train,
                                              log=dataclasses.replace(paper2.train.log, run_dir="runs/digit_paper3")),
            upright_start=True, height_follows_slope=True)
    if name == "paper4":
        # 'paper3' with what its seed 1 showed after 7.6M samples (results/digit_ppo/README.md):
        # - the exploration noise, not the policy, made most training episodes fall: its iteration-705
        #   actor on its own training distribution (scripts/digit_ppo/training_baselines.py, 18 worlds
        #   x 300 HL steps, seeds 777 / 778) falls in 0 / 6 % of the worlds deterministically, 17 / 17 %
        #   with half the training std and 67 / 50 % with the training std itself (std_fraction 0.1),
        #   so most of its batches' episodes end in falls the noise made. So half the std, still fixed
        #   (the paper's fixed covariance). A 30-iteration branch of that run with half the std had
        #   episodes of 271 HL steps against 206 and the same periodic SWEEP; whether it tracks better
        #   from the start is what this preset's runs measure;
        # - the TSID let the base rise up to 6.7 cm above its height reference at 1.5 m/s, the speed of
        #   every command-grid fall (scripts/digit_ppo/height_tracking.py); weight 10 on the height task
        #   holds it within 8 mm, and the ALIP planner's test walks keep no fall and the same speeds
        #   (scripts/digit_ppo/alip_tsid_weights.py).
        paper3 = digit_preset("paper3")
        return dataclasses.replace(
            paper3, train=dataclasses.replace(paper3.train, policy=dataclasses.replace(paper3.train.policy,
                                                                                       std_fraction=0.05),
                                              log=dataclasses.replace(paper3.train.log, run_dir="runs/digit_paper4")),
            tsid_w_height=10.0)
    if name == "quick":
        return Config(train=TrainConfig(iterations=2, steps_per_iter=30, policy=policy,
                                        log=LogConfig(run_dir="runs/digit_quick", eval_every=2)),
                      num_worlds=4, eval_worlds=1, slope_max_deg=10.0)
    return Config(train=TrainConfig(iterations=1, steps_per_iter=8, policy=dataclasses.replace(policy, hidden=32),
                                    log=LogConfig(run_dir="runs/digit_smoke", eval_every=1, wandb=False,
                                                  progress=False)),
                  num_worlds=2, eval_worlds=1, slope_max_deg=10.0)


def parse(argv) -> Config:
    """--preset (or the preset name as the first argument), --collector, --ray-address and
    --workers, then tyro overrides of every Config field on top of the preset (e.g.
    --train.ppo.lr 1e-4, --resume RUN_DIR)."""
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--preset", default="default", choices=PRESETS)
    p.add_argument("--collector", choices=("single", "multiprocess", "ray"))
    p.add_argument("--ray-address", default=None)
    p.add_argument("--workers", type=int, default=None)
    argv = list(argv)
    if argv and argv[0] in PRESETS:  # positional form, as the planar recipes and cluster.submit write it
        argv = ["--preset", argv[0], *argv[1:]]
    known, rest = p.parse_known_args(argv)
    cfg = digit_preset(known.preset)
    col = cfg.train.collector
    if known.collector:
        col = dataclasses.replace(col, backend=known.collector)
    if known.ray_address is not None:
        col = dataclasses.replace(col, backend="ray", ray_address=known.ray_address)
    if known.workers is not None:
        col = dataclasses.replace(col, workers=known.workers)
    cfg = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, collector=col))
    return tyro.cli(Config, default=cfg, args=rest,
                    description=__doc__ + f"\nPreset options: --preset {{{','.join(PRESETS)}}}, --collector "
                    "{single,multiprocess,ray}, --ray-address ADDR, --workers N.")


if __name__ == "__main__":
    main("digit", parse(sys.argv[1:]))
