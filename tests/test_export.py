"""Exported HL actor (TorchScript, ONNX) gives the native actor's actions along a rollout,
recurrent state included (episodes of 40 steps: the state is reset twice)."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "recipes"))

import export_policy  # noqa: E402

CKPT = Path(__file__).resolve().parents[1] / "results/rabbit_ppo/checkpoint_iter525.pt"


def test_exported_actor_matches_native(tmp_path):
    pytest.importorskip("onnxruntime")
    out = export_policy.main(export_policy.Config(checkpoint=CKPT, robot="rabbit", out=tmp_path, check_steps=100))
    assert out["paths"]["torchscript"].stat().st_size > 10_000 and out["paths"]["onnx"].stat().st_size > 10_000
    assert out["max_abs_err"]["torchscript"] < 1e-5
    assert out["max_abs_err"]["onnx"] < 1e-5


def test_feedforward_actor_is_rejected():
    from envs import make_env  # noqa: PLC0415
    from tsl_rl.export import DeployedActor  # noqa: PLC0415
    from tsl_rl.policy import PolicyConfig, make_actor_critic  # noqa: PLC0415

    spec = make_env("rabbit", num_worlds=1).action_spec
    actor, _ = make_actor_critic(PolicyConfig(recurrent=False, hidden=8), 9, spec)
    with pytest.raises(ValueError, match="expected a recurrent tsl_rl actor"):
        DeployedActor(actor)


def test_exported_digit_actor_matches_native(tmp_path):
    """The 3D env's actor (mirrored observation, 2 x 32 units from the smoke preset) round-trips
    through TorchScript and ONNX too."""
    pytest.importorskip("onnxruntime")
    import dataclasses  # noqa: PLC0415

    import digit_ppo  # noqa: PLC0415
    import task_space_ppo  # noqa: PLC0415

    cfg = digit_ppo.digit_preset("smoke")
    cfg = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, log=dataclasses.replace(
        cfg.train.log, run_dir=str(tmp_path / "run"), eval_every=0)))
    task_space_ppo.main("digit", cfg)
    ckpt = sorted((tmp_path / "run" / "checkpoints").glob("iter_*.pt"))[-1]
    out = export_policy.main(export_policy.Config(checkpoint=ckpt, robot="digit", out=tmp_path, check_steps=20))
    assert out["max_abs_err"]["torchscript"] < 1e-5 and out["max_abs_err"]["onnx"] < 1e-5
