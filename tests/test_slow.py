"""Long runs kept out of CI's default run: `python -m pytest -m slow`."""

import dataclasses
from pathlib import Path

import gym_ppo
import pytest


@pytest.mark.slow
def test_pendulum_reaches_return(tmp_path):
    # random policy: about -1200; budget: 150 iterations x 8 envs x 200 steps = 240,000 steps.
    # Measured 2026-12-12 on this machine: eval return -632 at 240k steps (bench/results_pendulum.md)
    cfg = gym_ppo.Config()
    cfg.train = dataclasses.replace(cfg.train, log=dataclasses.replace(cfg.train.log, run_dir=str(tmp_path),
                                                                       progress=False))
    m = gym_ppo.main(cfg)
    assert m["frames"] == 240_000
    assert m["eval/return"] > -800, m["eval/return"]


@pytest.mark.slow
def test_fl_trained_walker_policy_tracks_sweep_under_flat_foot_idqp():
    """The policy half of FLAT_FOOT_IDQP's acceptance: the FL-trained Walker2D policy (iter 735)
    on SWEEP, 5 worlds, high and low gains: no fall, RMSE <= 1.5 x its FL RMSE (measured 0.291 vs
    0.223 and 0.277 vs 0.232)."""
    import numpy as np  # noqa: PLC0415
    from fig_speed_tracking import gains  # noqa: PLC0415

    from envs import EnvFactory  # noqa: PLC0415
    from envs.scenarios import SWEEP  # noqa: PLC0415
    from tsl_rl.control.idqp import FLAT_FOOT_IDQP  # noqa: PLC0415
    from tsl_rl.experiment import run_policy  # noqa: PLC0415
    from tsl_rl.metrics import speed_rmse  # noqa: PLC0415

    ck = Path(__file__).resolve().parents[1] / "results/walker2d_ppo/checkpoint_iter735.pt"
    for g in ("high", "low"):
        rmse = {}
        for name, over in (("fl", dict(low_level="fast")), ("idqp", dict(low_level="idqp", idqp=FLAT_FOOT_IDQP))):
            logs, _, _ = run_policy(ck, "walker2d", 5, 900_001, env_factory=EnvFactory, speed_profile=SWEEP,
                                     fl=gains("walker2d", g), **over)
            term = logs["terminated"][..., 0]
            assert not term.any(), (g, name)
            rmse[name] = float(np.nanmax(speed_rmse(logs)))
        assert rmse["idqp"] <= 1.5 * rmse["fl"], (g, rmse)
