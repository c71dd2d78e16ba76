"""Exported HL actor (TorchScript, ONNX) gives the native actor's actions along a rollout,
recurrent state included (episodes of 40 steps: the state is reset twice)."""

import sys
from pathlib import Path

import export_policy
import pytest

CKPT = Path(__file__).resolve().parents[1] / "results/rabbit_ppo/checkpoint_iter525.pt"


def test_exported_actor_matches_native(tmp_path):
    pytest.importorskip("onnxruntime")
    out = export_policy.main(export_policy.Config(checkpoint=CKPT, robot="rabbit", out=tmp_path, check_steps=100))
    assert out["paths"]["torchscript"].stat().st_size > 10_000 and out["paths"]["onnx"].stat().st_size > 10_000
    assert out["max_abs_err"]["torchscript"] < 1e-5
    assert out["max_abs_err"]["onnx"] < 1e-5
    # both files say what they are: robot, input and output names, bounds, HL rate, source
    from tsl_rl.export import read_metadata  # noqa: PLC0415

    meta = [read_metadata(out["paths"][k]) for k in ("torchscript", "onnx")]
    assert meta[0] == meta[1]
    m = meta[0]
    assert m["robot"] == "rabbit" and m["observation"][:2] == ["x", "y"] and m["observation"][-1] == "alpha"
    assert m["action"] == ["p_sw_x", "p_sw_y", "pitch", "dh"] and len(m["action_low"]) == 4
    gaps = [hi - lo for lo, hi in zip(m["action_low"], m["action_high"], strict=True)]
    assert gaps[1] == 0 and gaps[0] > 0 and gaps[2] > 0 and gaps[3] > 0  # planar: no lateral landing offset
    assert abs(m["hl_rate_hz"] - 1 / 0.03) < 1e-6 and m["iteration"] == 525 and len(m["checkpoint_sha256"]) == 64
    assert (m["obs_dim"], m["act_dim"], m["inputs"]) == (9, 4, ["obs", "h", "c"])
    import tsl_rl  # noqa: PLC0415

    assert m["exported_with"] == tsl_rl.__version__ and m["trained_with"] == "unknown"  # committed before the field
    import onnxruntime  # noqa: PLC0415

    custom = onnxruntime.InferenceSession(str(out["paths"]["onnx"])).get_modelmeta().custom_metadata_map
    assert "tsl_rl" in custom


def test_feedforward_actor_is_rejected():
    from envs import make_env  # noqa: PLC0415
    from tsl_rl.export import DeployedActor  # noqa: PLC0415
    from tsl_rl.policy import ActorCritic, PolicyConfig  # noqa: PLC0415

    spec = make_env("rabbit", num_worlds=1).action_spec
    actor = ActorCritic(PolicyConfig(recurrent=False, hidden=8), 9, spec).actor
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


def test_runtime_loop_without_torchrl_matches_native_rollout(tmp_path):
    """recipes/run_exported.py drives the numpy core from the ONNX file: the same actions as the
    native actor on the TorchRL env (same seed), and the loop's process never imports torch."""
    pytest.importorskip("onnxruntime")
    import subprocess  # noqa: PLC0415

    import numpy as np  # noqa: PLC0415
    import run_exported  # noqa: PLC0415
    import torch  # noqa: PLC0415
    from torchrl.envs import ExplorationType, set_exploration_type  # noqa: PLC0415

    from envs import EnvFactory  # noqa: PLC0415
    from tsl_rl import checkpoint as ckpt_io  # noqa: PLC0415
    from tsl_rl.policy import PolicyConfig  # noqa: PLC0415
    from tsl_rl.train import TrainingEnvFactory, load_actor  # noqa: PLC0415

    out = export_policy.main(export_policy.Config(checkpoint=CKPT, robot="rabbit", out=tmp_path, check_steps=2))
    onnx = out["paths"]["onnx"]
    cfg = run_exported.Config(onnx=onnx, robot="rabbit", worlds=2, steps=60, speed=0.5)
    loop = run_exported.run(cfg)
    pcfg = PolicyConfig(**ckpt_io.load(CKPT)["config"]["policy"])
    env = TrainingEnvFactory(EnvFactory("rabbit", num_worlds=2, speed_range=(0.5, 0.5), speed_resample_prob=0.0),
                             pcfg)()
    actor, _ = load_actor(str(CKPT), 9, env.base_env.action_spec)
    env.set_seed(cfg.seed)
    td = env.reset()
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        for k in range(cfg.steps):
            td = actor(td)
            assert np.abs(td["action"].numpy() - loop["actions"][k]).max() < 1e-4, k
            td = env.step(td)["next"]
    assert loop["falls"] == 0
    probe = ("import runpy, sys; sys.argv = ['run_exported.py', '--onnx', sys.argv[1], '--steps', '5']; "
             "runpy.run_path('recipes/run_exported.py', run_name='__main__'); "
             "bad = [m for m in ('torch', 'torchrl', 'tensordict') if m in sys.modules]; "
             "assert not bad, bad")
    root = Path(__file__).resolve().parents[1]
    res = subprocess.run([sys.executable, "-c", probe, str(onnx)], cwd=root, capture_output=True, timeout=300)
    assert res.returncode == 0, res.stderr.decode()[-2000:]


def test_digit_runtime_loop_without_torchrl_matches_native_rollout(tmp_path):
    """The same deployment loop for Digit: envs/spatial_core.py (TSID included) from the ONNX file of
    a (smoke-trained) Digit actor gives the native actor's actions on SpatialEnv, with a lateral
    command, and imports no torch / TorchRL / tensordict."""
    pytest.importorskip("onnxruntime")
    import dataclasses  # noqa: PLC0415
    import subprocess  # noqa: PLC0415

    import digit_ppo  # noqa: PLC0415
    import numpy as np  # noqa: PLC0415
    import run_exported  # noqa: PLC0415
    import task_space_ppo  # noqa: PLC0415
    import torch  # noqa: PLC0415
    from torchrl.envs import ExplorationType, set_exploration_type  # noqa: PLC0415

    from envs import EnvFactory  # noqa: PLC0415
    from tsl_rl import checkpoint as ckpt_io  # noqa: PLC0415
    from tsl_rl.policy import PolicyConfig  # noqa: PLC0415
    from tsl_rl.train import TrainingEnvFactory, load_actor  # noqa: PLC0415

    cfg = digit_ppo.digit_preset("smoke")
    cfg = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, log=dataclasses.replace(
        cfg.train.log, run_dir=str(tmp_path / "run"))))
    task_space_ppo.main("digit", cfg)
    ckpt = next((tmp_path / "run" / "checkpoints").glob("iter_*.pt"))
    onnx = export_policy.main(export_policy.Config(checkpoint=ckpt, robot="digit", out=tmp_path, check_steps=2))
    loop_cfg = run_exported.Config(onnx=onnx["paths"]["onnx"], robot="digit", worlds=1, steps=12, speed=0.4,
                                   speed_y=0.1)
    loop = run_exported.run(loop_cfg)
    pcfg = PolicyConfig(**ckpt_io.load(ckpt)["config"]["policy"])
    base = EnvFactory("digit", num_worlds=1, speed_range=(0.4, 0.4), speed_range_y=(0.1, 0.1), speed_resample_prob=0.0,
                      slope_range_deg=(0.0, 0.0))
    env = TrainingEnvFactory(base, pcfg)()
    actor, _ = load_actor(str(ckpt), 9, env.base_env.action_spec)
    env.set_seed(loop_cfg.seed)
    td = env.reset()
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        for k in range(loop_cfg.steps):
            td = actor(td)
            assert np.abs(td["action"].numpy() - loop["actions"][k]).max() < 1e-4, k
            td = env.step(td)["next"]
    with pytest.raises(ValueError, match="speed_y"):
        run_exported.make_core(run_exported.Config(onnx=onnx["paths"]["onnx"], robot="rabbit", speed_y=0.2))
    probe = ("import runpy, sys; sys.argv = ['run_exported.py', '--onnx', sys.argv[1], '--robot', 'digit', '--steps', "
             "'3']; runpy.run_path('recipes/run_exported.py', run_name='__main__'); "
             "bad = [m for m in ('torch', 'torchrl', 'tensordict') if m in sys.modules]; assert not bad, bad")
    root = Path(__file__).resolve().parents[1]
    res = subprocess.run([sys.executable, "-c", probe, str(onnx["paths"]["onnx"])], cwd=root, capture_output=True,
                         timeout=300)
    assert res.returncode == 0, res.stderr.decode()[-2000:]
