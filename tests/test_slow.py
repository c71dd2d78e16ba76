"""Long runs kept out of CI's default run: `python -m pytest -m slow`."""

import dataclasses
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "recipes"))

import gym_ppo  # noqa: E402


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
