import math

import pytest
import torch
from torchrl.envs import ExplorationType, set_exploration_type

from envs import make_env
from tests.memory_env import CueEnv
from tsl_rl.policy import PolicyConfig, make_actor_critic
from tsl_rl.ppo import PPOConfig
from tsl_rl.train import LogConfig, TrainConfig, train, training_env


class CueFactory:
    def __init__(self, policy):
        self.policy = policy

    def __call__(self):
        return training_env(CueEnv(num_envs=64, horizon=8), self.policy)


def _train_cue(tmp_path, recurrent: bool) -> float:
    policy = PolicyConfig(hidden=32, layers=1, recurrent=recurrent, std_fraction=0.05)
    cfg = TrainConfig(seed=0, iterations=50, steps_per_iter=16, learner_threads=1,
                      ppo=PPOConfig(lr=3e-3, epochs=4, segment_length=16, minibatch_segments=32, gamma=0.9,
                                    target_kl=0.0),
                      policy=policy, log=LogConfig(run_dir=str(tmp_path / f"cue_{recurrent}"), wandb=False,
                                                   progress=False, eval_every=0, checkpoint_every=100))
    r = train(cfg, CueFactory(policy))["reward_mean"]
    print(f"recurrent={recurrent}: final mean reward {r:.3f}")
    return r


def test_lstm_solves_memory_task_and_feedforward_does_not(tmp_path):
    r_lstm = _train_cue(tmp_path, recurrent=True)
    r_ff = _train_cue(tmp_path, recurrent=False)
    # per-step reward: 0 at the cue step, -(a - cue)^2 after; memoryless optimum -7/8 (1 + std^2)
    assert r_lstm > -0.1, r_lstm
    assert r_ff < -0.6, r_ff
    assert not math.isnan(r_lstm)


def test_actor_samples_with_the_configured_fixed_std():
    env = make_env("rabbit", num_worlds=2)
    cfg = PolicyConfig(std_fraction=0.1)
    actor, _ = make_actor_critic(cfg, 9, env.action_spec)
    tenv = training_env(env, cfg)
    with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
        td = actor(tenv.reset())
    span = torch.tensor(env.cfg.action_high) - torch.tensor(env.cfg.action_low)
    expected = torch.clamp(0.1 * span, min=cfg.min_std)
    assert torch.allclose(td["scale"][0], expected.float(), atol=1e-6)
    low, high = torch.tensor(env.cfg.action_low), torch.tensor(env.cfg.action_high)
    assert torch.all(td["loc"] >= low - 1e-6) and torch.all(td["loc"] <= high + 1e-6)


def test_torn_last_metrics_row_is_dropped_with_a_warning(tmp_path):
    from tsl_rl.train import _CSV  # noqa: PLC0415

    path = tmp_path / "metrics.csv"
    log = _CSV(path)
    for it in (1, 2, 3):
        log.write({"iteration": it, "loss": 0.5 * it})
    text = path.read_text()
    path.write_text(text[: text.rindex("\n", 0, len(text) - 1) + 2])  # the last row cut to "3"
    with pytest.warns(RuntimeWarning, match="incomplete row"):
        _CSV(path, keep_until=3)
    rows = path.read_text().splitlines()
    assert rows == ["iteration,loss", "1,0.5", "2,1.0"]
    _CSV(path, keep_until=1)
    assert path.read_text().splitlines() == ["iteration,loss", "1,0.5"]
    path.write_text("iteration,loss\n1,0.5\n2,")  # cut after a separator: no newline at the end
    with pytest.warns(RuntimeWarning, match="incomplete row"):
        _CSV(path)
    assert path.read_text().splitlines() == ["iteration,loss", "1,0.5"]


@pytest.mark.parametrize("lr", [float("inf"), 1e6])
def test_a_diverging_update_stops_before_it_is_saved(tmp_path, lr):
    """lr inf: non-finite weights are rolled back and the run stops with a clear error before its
    checkpoint (every checkpoint on disk stays finite); lr 1e6: the runaway critic loss warns."""
    from tsl_rl import checkpoint as ckpt_io  # noqa: PLC0415

    policy = PolicyConfig(hidden=16, layers=1, recurrent=True, std_fraction=0.05)
    cfg = TrainConfig(seed=0, iterations=3, steps_per_iter=8, learner_threads=1,
                      ppo=PPOConfig(lr=lr, epochs=2, segment_length=8, minibatch_segments=32, target_kl=0.0),
                      policy=policy, log=LogConfig(run_dir=str(tmp_path / "run"), wandb=False, progress=False,
                                                   eval_every=0, checkpoint_every=1))
    if lr == float("inf"):
        with pytest.raises(FloatingPointError, match="non-finite weights"):
            train(cfg, CueFactory(policy))
    else:
        with pytest.warns(RuntimeWarning, match="critic loss"):
            try:
                train(cfg, CueFactory(policy))
            except FloatingPointError:
                pass  # huge steps may also end non-finite: then it stopped as above
    for p in (tmp_path / "run" / "checkpoints").glob("iter_*.pt"):
        ck = ckpt_io.load(p)
        for part in ("actor", "critic"):
            for k, v in ck[part].items():
                assert torch.isfinite(v).all(), (p, part, k)


def test_a_run_dir_is_locked_while_its_run_lives(tmp_path):
    import socket  # noqa: PLC0415
    import subprocess  # noqa: PLC0415
    import sys  # noqa: PLC0415

    from tsl_rl.io import RunDirLocked  # noqa: PLC0415

    policy = PolicyConfig(hidden=16, layers=1, recurrent=True, std_fraction=0.05)
    cfg = TrainConfig(seed=0, iterations=1, steps_per_iter=8, learner_threads=1, policy=policy,
                      ppo=PPOConfig(epochs=1, segment_length=8, minibatch_segments=32),
                      log=LogConfig(run_dir=str(tmp_path / "run"), wandb=False, progress=False, eval_every=0))
    lock = tmp_path / "run" / ".lock"
    lock.parent.mkdir()
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        lock.write_text(f"{socket.gethostname()} {live.pid}")  # a live run holds the dir
        with pytest.raises(RunDirLocked, match=f"pid {live.pid}"):
            train(cfg, CueFactory(policy))
        assert not (tmp_path / "run" / "metrics.csv").exists()  # refused before writing anything
    finally:
        live.kill()
        live.wait()
    with pytest.warns(RuntimeWarning, match="taking over the lock"):  # its process is gone: stale
        train(cfg, CueFactory(policy))
    assert not lock.exists() and (tmp_path / "run" / "metrics.csv").exists()  # released at the end
    lock.write_text("another-host 1")
    with pytest.raises(RunDirLocked, match="another-host"):
        train(cfg, CueFactory(policy))
