"""What the training batches' speed error |v_avg_x - v_des_x| (metrics.csv `speed_abs_err`) means on
a run's own training distribution: the same env (its recipe.json `train_env`: random commands with
ramps, slopes, flat fraction) under three policies, one episode of each world, the same seed:

- `stand`: |v_des_x| itself, the error of a robot that never moves (no simulation);
- `alip`: the ALIP planner on the compiled TSID (the model-based stack, tsl_rl.planners);
- `actor`: a checkpoint's actor, deterministic (e.g. the run's best_actor.pt);
- `actor xS`: the same actor with its exploration noise, std x S (S = 1: as in training
  collection), for each S of STD_SCALES (comma-separated, e.g. 0.5,1; none by default).

Each reports the mean error over the steps before each world's first fall, the fraction of worlds
that fall, and the mean error per window of 100 HL steps.

    OMP_NUM_THREADS=1 python scripts/digit_ppo/training_baselines.py RUN_RESULTS_DIR [CHECKPOINT] [SEED] [STD_SCALES]
    e.g. ... results/digit_ppo/paper3_s1 results/digit_ppo/paper3_s1/best_actor.pt 777 0.5,1

SEED (default 777) seeds the worlds; never the held-out 424242 / 31337.
"""

import json
import sys
from pathlib import Path

import numpy as np
import torch

from envs import EnvFactory, make_env
from tsl_rl.experiment import run_policy
from tsl_rl.planners import alip3d_planner_for
from tsl_rl.rollout import rollout


def _report(name: str, v_avg: np.ndarray, v_des: np.ndarray, term: np.ndarray) -> None:
    """v_avg, v_des, term: (T, N) arrays; steps after a world's first fall are left out."""
    alive = ~np.maximum.accumulate(term, axis=0)  # before the fall: the falling step and later ones are out
    err = np.abs(v_avg - v_des)
    windows = [f"{err[a:a + 100][alive[a:a + 100]].mean():.3f}" if alive[a:a + 100].any() else "-"
               for a in range(0, len(err), 100)]
    print(f"{name:9s}: |v_avg - v_des| {err[alive].mean():.3f} m/s over {int(alive.sum())} steps; "
          f"falls {term.any(0).mean():.0%} of {term.shape[1]} worlds; per 100 steps {' '.join(windows)}", flush=True)


def main(run: str, checkpoint: str, seed: int, std_scales: tuple[float, ...] = ()) -> None:
    if seed in (424242, 31337):
        raise SystemExit(f"seed {seed} is held out for final evaluations; pick another")
    cfg = json.loads((Path(run) / "recipe.json").read_text())["train_env"]
    cfg = {k: v for k, v in cfg.items() if k != "robot"}
    env = make_env("digit", **cfg)
    torch.manual_seed(seed)
    logs = rollout(env, alip3d_planner_for(env), cfg["episode_steps"], seed=seed, stop_on_done=False)
    v_des = logs["info/v_des"][..., 0]
    _report("stand", np.zeros_like(v_des), v_des, np.zeros_like(v_des, dtype=bool))
    _report("alip", logs["info/v_avg"][..., 0], v_des, logs["terminated"][..., 0])
    if checkpoint:
        over = {k: cfg[k] for k in ("speed_resample_prob", "speed_ramp_prob", "speed_ramp_s", "slope_range_deg",
                                    "slope_flat_prob", "speed_range", "speed_range_y")}
        logs, _, _ = run_policy(checkpoint, "", cfg["num_worlds"], seed, env_factory=EnvFactory, **over)
        if not np.array_equal(logs["info/v_des"][0, :, 0], v_des[0]):
            print("note: the actor's worlds drew other first commands than the planner's")
        _report("actor", logs["info/v_avg"][..., 0], logs["info/v_des"][..., 0], logs["terminated"][..., 0])
        for s in std_scales:
            logs, _, _ = run_policy(checkpoint, "", cfg["num_worlds"], seed, env_factory=EnvFactory, std_scale=s,
                                    **over)
            _report(f"actor x{s:g}", logs["info/v_avg"][..., 0], logs["info/v_des"][..., 0],
                    logs["terminated"][..., 0])


if __name__ == "__main__":
    if len(sys.argv) not in (2, 3, 4, 5):
        raise SystemExit(__doc__)
    main(sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else "", int(sys.argv[3]) if len(sys.argv) > 3 else 777,
         tuple(float(x) for x in sys.argv[4].split(",")) if len(sys.argv) > 4 else ())
