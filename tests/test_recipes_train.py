import dataclasses
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "recipes"))

import gym_ppo  # noqa: E402
import task_space_ppo  # noqa: E402


@pytest.mark.parametrize("robot", ["rabbit", "walker2d"])
def test_task_space_ppo_smoke(robot, tmp_path):
    cfg = task_space_ppo.presets(robot)["smoke"]
    cfg = dataclasses.replace(cfg, train=dataclasses.replace(
        cfg.train, log=dataclasses.replace(cfg.train.log, run_dir=str(tmp_path))))
    m = task_space_ppo.main(robot, cfg)
    assert m["iteration"] == 2 and m["frames"] == 2 * 2 * 40
    assert (tmp_path / "eval.csv").read_text().count("\n") == 2
    assert len(list((tmp_path / "checkpoints").glob("iter_*.pt"))) == 1


def test_gym_ppo_smoke(tmp_path):
    cfg = gym_ppo.Config(num_envs=2)
    cfg.train = dataclasses.replace(cfg.train, iterations=2, steps_per_iter=20,
                                    log=dataclasses.replace(cfg.train.log, run_dir=str(tmp_path), progress=False,
                                                            eval_every=2))
    m = gym_ppo.main(cfg)
    assert m["iteration"] == 2 and "eval/return" in m
