import csv
import dataclasses
import os

import pytest
import torch
from tensordict.nn import TensorDictSequential
from torchrl.envs.utils import ExplorationType, set_exploration_type
from torchrl.modules import set_recurrent_mode

from envs import EnvFactory
from tsl_rl.collect import CollectorConfig, make_collector
from tsl_rl.policy import ActorCritic, PolicyConfig, RolloutPolicy, parts
from tsl_rl.ppo import PPO, PPOConfig
from tsl_rl.train import LogConfig, TrainConfig, TrainingEnvFactory, train

POLICY = PolicyConfig(hidden=16, layers=1)
T = 12


def _factory():
    return TrainingEnvFactory(EnvFactory("rabbit", num_worlds=2), POLICY)


def _actor_critic():
    env = _factory()()
    return ActorCritic(POLICY, 9, env.action_spec)


def _batch(backend: str, workers: int, fused: bool = True):
    ac = _actor_critic()
    policy = ac.collection_policy(collect_critic=True) if fused else TensorDictSequential(ac.actor, ac.critic)
    cfg = CollectorConfig(backend=backend, workers=workers)
    n = workers if backend != "single" else 1
    col = make_collector(cfg, _factory(), policy, frames_per_batch=2 * T * n, total_frames=2 * T * n * 10)
    data = next(iter(col))
    col.shutdown()
    return data.reshape(-1, data.shape[-1])


def _structure(td):
    return {k: tuple(v.shape[2:]) for k, v in td.items(include_nested=True, leaves_only=True)}


@pytest.fixture(scope="module")
def ray_local():
    ray = pytest.importorskip("ray")
    os.environ.update(RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER="0", RAY_AUTH_MODE="disabled", RAY_USAGE_STATS_ENABLED="0")
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ray.init(_node_ip_address="127.0.0.1", include_dashboard=False, num_cpus=2, log_to_driver=False,
             object_store_memory=200 * 2**20, runtime_env={"env_vars": {"PYTHONPATH": here}})
    yield ray
    ray.shutdown()


def test_backends_yield_identical_structure(ray_local):
    single = _batch("single", 1)
    multi = _batch("multiprocess", 2)
    ray_b = _batch("ray", 2)
    assert single.shape == (2, T) and multi.shape == (4, T) and ray_b.shape == (4, T)
    assert _structure(single) == _structure(multi) == _structure(ray_b)


def test_rollout_policy_is_the_torchrl_modules_step():
    """The fused collection policy gives bit-identical outputs to TensorDictSequential(actor,
    critic) in every exploration mode (sampled actions included, from the same RNG state), with
    recurrent states reset exactly where is_init is set; and a collected batch is the same."""
    ac = _actor_critic()
    for norm in ac.normalizers():
        norm.update(torch.randn(200, 9) * 2 + 0.5)
    ref, fast = TensorDictSequential(ac.actor, ac.critic), ac.collection_policy(collect_critic=True)
    td = _factory()().reset()
    for k in ("rs_h_a", "rs_c_a", "rs_h_c", "rs_c_c"):
        td[k] = torch.randn_like(td[k])
    td["is_init"][0] = False  # world 0 carries its state, world 1 starts an episode
    for mode in (ExplorationType.RANDOM, ExplorationType.DETERMINISTIC, None):
        outs = []
        for pol in (ref, fast, lambda td: ac.step(td, critic=True)):
            torch.manual_seed(5)
            with torch.no_grad(), set_exploration_type(mode):
                outs.append(pol(td.clone()))
        a, b, c = outs
        assert all(torch.equal(b[k], c[k]) for k in b.keys(True, True))  # the policy is ActorCritic.step
        assert set(a.keys(True, True)) - set(b.keys(True, True)) == {"obs_n_a", "emb_a", "obs_n_c", "emb_c"}
        for k in b.keys(True, True):
            assert torch.equal(a[k], b[k]), (mode, k)
        assert torch.equal(b["action"], b["loc"]) == (mode is not ExplorationType.RANDOM)
    ff = ActorCritic(PolicyConfig(hidden=8, recurrent=False), 9, _factory()().action_spec)
    assert isinstance(ff.collection_policy(), TensorDictSequential)
    with pytest.raises(ValueError, match="needs recurrent networks"):
        RolloutPolicy(ff.actor, ff.critic)
    with pytest.raises(ValueError, match="needs recurrent networks"):
        ff.step(td.clone())
    with pytest.raises(ValueError, match="not built by tsl_rl.policy.ActorCritic"):
        RolloutPolicy(TensorDictSequential(), TensorDictSequential())
    assert "critic" not in dict(ac.collection_policy().named_children())  # the trainer's: the actor's weights only
    batches = []
    for fused in (False, True):
        torch.manual_seed(11)
        batches.append(_batch("single", 1, fused=fused))
    for k in ("action", "action_log_prob", "state_value", "observation", ("next", "reward"), "rs_h_c"):
        assert torch.equal(batches[0][k], batches[1][k]), k
    for b in batches:  # the ("next", ...) copies of the recurrent states are dropped (DropNextKeys)
        assert "rs_h_a" not in b["next"].keys() and "rs_c_c" not in b["next"].keys()


def test_gae_never_reads_the_next_recurrent_states():
    """What DropNextKeys relies on: advantages and value targets are the same to the bit with and
    without ("next", rs_*), truncations inside the rows included."""
    from torchrl.collectors import Collector

    ac = _actor_critic()
    factory = TrainingEnvFactory(EnvFactory("rabbit", num_worlds=3, episode_steps=20), POLICY)
    col = Collector(factory, ac.collection_policy(collect_critic=True), frames_per_batch=3 * 70, total_frames=3 * 70)
    data = next(iter(col))
    col.shutdown()
    assert data["next", "truncated"].sum() >= 3 and "rs_h_c" in data["next"].keys()
    ppo = PPO(PPOConfig(), ac, shifted_budget=5)
    full, dropped = data.clone(), data.clone().exclude(*[("next", k) for k in ("rs_h_a", "rs_c_a", "rs_h_c", "rs_c_c")])
    with torch.no_grad(), set_recurrent_mode(True):
        ppo.gae(full)
        ppo.gae(dropped)
    assert torch.equal(full["advantage"], dropped["advantage"])
    assert torch.equal(full["value_target"], dropped["value_target"])


@pytest.mark.parametrize("layers", [1, 2])
def test_learner_critic_pass_is_what_a_collecting_critic_gives(layers):
    """The trainer collects with the actor alone; critic_pass then writes the critic's recurrent
    states (bit-identical to a collecting critic's), values and bootstraps, and the advantages
    match the collecting critic + recurrent-mode GAE path to float rounding, truncations inside the
    rows included."""

    pcfg = dataclasses.replace(POLICY, layers=layers)
    factory = TrainingEnvFactory(EnvFactory("rabbit", num_worlds=3, episode_steps=20), pcfg)
    ac = ActorCritic(pcfg, 9, factory().action_spec)
    for norm in ac.normalizers():
        norm.update(torch.randn(200, 9) * 2 + 0.5)
    batches = []
    for collect_critic in (True, False):
        torch.manual_seed(3)
        col = make_collector(CollectorConfig(), factory, ac.collection_policy(collect_critic=collect_critic),
                             frames_per_batch=3 * 70, total_frames=3 * 70)
        batches.append(next(iter(col)))
        col.shutdown()
    ref, fast = batches
    assert ref["next", "truncated"].sum() >= 3
    assert "state_value" not in fast.keys() and "rs_h_c" not in fast.keys() and "rs_h_c" not in fast["next"].keys()
    ppo = PPO(PPOConfig(), ac, shifted_budget=5)
    with torch.no_grad(), set_recurrent_mode(True):
        ppo.gae(ref)
    ppo_fast = PPO(PPOConfig(), ac)
    ac.critic_pass(fast)
    with torch.no_grad():
        ppo_fast.gae_given_values(fast)
    for k in ("action", "action_log_prob", "rs_h_c", "rs_c_c", "rs_h_a"):
        assert torch.equal(ref[k], fast[k]), k
    for k in ("state_value", ("next", "state_value"), "advantage", "value_target"):
        torch.testing.assert_close(fast[k], ref[k], rtol=1e-5, atol=1e-5, msg=str(k))
    assert fast["rs_h_c"].shape == (3, 70, layers, POLICY.hidden)
    with pytest.raises(ValueError, match="start with a reset"):
        ac.critic_pass(fast[:, 1:])
    ff = ActorCritic(PolicyConfig(hidden=8, recurrent=False), 9, factory().action_spec)
    with pytest.raises(ValueError, match="recurrent critic"):
        ff.critic_pass(fast)
    with pytest.raises(ValueError, match="state_value"):  # a feed-forward critic is collected with the actor
        PPO(PPOConfig(), ff).update(fast.exclude("state_value"))


@pytest.mark.parametrize("backend", ["ray", "multiprocess"])
def test_workers_get_weights_and_shared_normalization(backend, ray_local):
    ac = _actor_critic()
    actor = ac.actor
    policy = ac.collection_policy(collect_critic=False)  # what train() collects with
    col = make_collector(CollectorConfig(backend=backend, workers=2), _factory(), policy,
                         frames_per_batch=2 * 2 * T, total_frames=2 * 2 * T * 10)
    ppo = PPO(PPOConfig(epochs=1, segment_length=T, minibatch_segments=4), ac)
    it = iter(col)
    for _ in range(2):  # two training iterations through RayCollector
        data = next(it).reshape(-1, T)
        assert bool(data["is_init"][:, 0].all())  # every batch starts with a reset (Ray: reset_at_each_iter)
        before = {k: v.clone() for k, v in actor.state_dict().items()}
        ppo.update(data)
        for norm in ac.normalizers():
            norm.update(data["observation"])
        col.update_policy_weights_()
    made_with = parts(actor).head[2].state_independent_scale.exp().clone()  # the std the workers were made with
    ac.set_std_fraction(0.03)  # a scheduled fixed std (PolicyConfig.std_fraction_final) reaches every worker
    col.update_policy_weights_()
    data = next(it).reshape(-1, T)
    col.shutdown()
    std = parts(actor).head[2].state_independent_scale.exp()
    assert not torch.allclose(std, made_with)  # another std than the one the workers were made with
    assert torch.allclose(data["scale"], std.expand_as(data["scale"])), (data["scale"][0, 0], std)
    changed = [k for k, v in actor.state_dict().items() if not torch.equal(v, before[k])]
    assert any("weight" in k for k in changed) and any("mean" in k for k in changed)
    # every worker normalized with the driver's current statistics and acted with its weights
    norm_a = ac.normalizers()[0]
    assert norm_a.count > 0
    with torch.no_grad(), set_recurrent_mode(True):  # the driver's actor, normalizer included
        again = actor(data.clone().exclude("loc", "scale", "action"))
    assert torch.allclose(again["loc"], data["loc"], atol=1e-4)


def _resume_cfg(tmp_path, iterations):
    return TrainConfig(seed=3, iterations=iterations, steps_per_iter=T, learner_threads=1, policy=POLICY,
                       ppo=PPOConfig(epochs=2, segment_length=6, minibatch_segments=2),
                       log=LogConfig(run_dir=str(tmp_path), wandb=False, progress=False, checkpoint_every=1,
                                     eval_every=0))


def test_resume_reproduces_uninterrupted_run(tmp_path):
    full = train(_resume_cfg(tmp_path / "full", 3), _factory())
    train(_resume_cfg(tmp_path / "cut", 2), _factory())
    resumed = train(_resume_cfg(tmp_path / "cut", 3), _factory(), resume=str(tmp_path / "cut"))
    assert resumed["iteration"] == 3
    for k in ("loss_objective", "loss_critic", "reward_mean", "kl_approx"):
        assert resumed[k] == full[k], (k, resumed[k], full[k])


def test_lr_schedule_is_applied_and_survives_a_resume(tmp_path):
    """Annealed from iteration 2 to lr_final at the last (3rd) iteration: the logged lr follows
    PPOConfig.lr_at, a resume at 2 continues exactly, and the resumed metrics.csv (written by a run
    whose rows had no `lr` column yet) widens its header instead of dropping the new scalar."""
    ppo = PPOConfig(epochs=2, segment_length=6, minibatch_segments=2, lr=1e-3, lr_final=1e-4, lr_anneal_start=2)
    assert [ppo.lr_at(i, 3) for i in (1, 2, 3)] == pytest.approx([1e-3, 1e-3, 1e-4])
    assert abs(PPOConfig(lr=1e-3, lr_final=1e-4, lr_anneal_start=1).lr_at(6, 11) - 5.5e-4) < 1e-12
    with pytest.raises(ValueError, match="lr_final"):
        PPOConfig(lr=1e-4, lr_final=1e-3)

    def cfg(run, iterations):
        return dataclasses.replace(_resume_cfg(tmp_path / run, iterations), ppo=ppo)

    full = train(cfg("full", 3), _factory())
    train(cfg("cut", 2), _factory())
    csv_path = tmp_path / "cut" / "metrics.csv"
    rows = list(csv.DictReader(csv_path.open()))
    with csv_path.open("w", newline="") as f:  # as if written before the lr column existed
        w = csv.DictWriter(f, fieldnames=[k for k in rows[0] if k != "lr"], extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    resumed = train(cfg("cut", 3), _factory(), resume=str(tmp_path / "cut"))
    assert full["lr"] == resumed["lr"] == pytest.approx(1e-4)
    for k in ("loss_objective", "loss_critic", "kl_approx"):
        assert resumed[k] == full[k], (k, resumed[k], full[k])
    rows = list(csv.DictReader(csv_path.open()))
    assert [r["iteration"] for r in rows] == ["1", "2", "3"]
    assert [r["lr"] for r in rows][-1] != "" and float(rows[-1]["lr"]) == pytest.approx(1e-4)
    assert rows[0]["lr"] == "" and rows[0]["loss_objective"] != ""


class _KillWorkerOnce:
    """eval_fn that SIGKILLs one multiprocess collector worker after iteration 1."""

    def __init__(self, monkeypatch):
        import tsl_rl.train as train_mod  # noqa: PLC0415

        self.collectors, self.killed = [], False
        orig = train_mod.make_collector

        def spy(*a, **k):
            col = orig(*a, **k)
            self.collectors.append(col)
            return col

        monkeypatch.setattr(train_mod, "make_collector", spy)

    def __call__(self, actor):
        import signal  # noqa: PLC0415

        if not self.killed:
            proc = self.collectors[-1].procs[0]
            os.kill(proc.pid, signal.SIGKILL)
            proc.join(30)  # dead before the next iteration talks to it
            self.killed = True
        return {}


def _mp_cfg(tmp_path, restarts, iterations=2, checkpoint_every=5):
    base = _resume_cfg(tmp_path, iterations)
    return TrainConfig(**{**base.__dict__, "collector": CollectorConfig(backend="multiprocess", workers=2),
                          "collector_restarts": restarts,
                          "log": LogConfig(run_dir=str(tmp_path), wandb=False, progress=False,
                                           checkpoint_every=checkpoint_every, eval_every=1)})


@pytest.mark.fault(
    "dead_worker",
    fault="collector worker dies (SIGKILL)",
    behaviour=("the iteration is retried on a new collector (`TrainConfig.collector_restarts`, default 2); the "
               "retried batch equals the one a resumed run collects. With no restarts left: the last finished "
               "iteration is checkpointed and `CollectorFailure` says where and how to `--resume`"),
    counter="`RuntimeWarning` per restart",
)
def test_dead_worker_is_replaced_like_a_resume(tmp_path, monkeypatch):
    """A worker killed after iteration 1 is replaced by a new collector; iteration 2 then equals
    a run resumed from iteration 1's checkpoint (a fresh multiprocess collector either way)."""
    train(_mp_cfg(tmp_path / "cut", 2, iterations=1, checkpoint_every=1), _factory(), lambda actor: {})
    resumed = train(_mp_cfg(tmp_path / "cut", 2), _factory(), lambda actor: {}, resume=str(tmp_path / "cut"))
    killer = _KillWorkerOnce(monkeypatch)
    with pytest.warns(RuntimeWarning, match="restarting the collector"):
        hit = train(_mp_cfg(tmp_path / "hit", 2), _factory(), killer)
    assert killer.killed and len(killer.collectors) == 2 and hit["iteration"] == 2
    for k in ("loss_objective", "loss_critic", "reward_mean"):
        assert hit[k] == resumed[k], (k, hit[k], resumed[k])


@pytest.mark.fault("dead_worker")
def test_dead_worker_without_restarts_stops_with_checkpoint(tmp_path, monkeypatch):
    from tsl_rl import checkpoint as ckpt_io  # noqa: PLC0415
    from tsl_rl.train import CollectorFailure  # noqa: PLC0415

    killer = _KillWorkerOnce(monkeypatch)
    with pytest.raises(CollectorFailure, match=r"iteration 2 .*--resume"):
        train(_mp_cfg(tmp_path, 0), _factory(), killer)
    _, ck = ckpt_io.load_latest_good(tmp_path / "checkpoints")
    assert ck["iteration"] == 1  # checkpoint_every=5, but the finished iteration was saved


@pytest.mark.fault(
    "ray_reproducibility",
    fault="Ray runs not reproducible (found by the soak test)",
    behaviour=("Ray workers are fresh processes with unseeded torch RNGs, so the exploration noise differed "
               "between two identical runs (and between a run and its resume); `tsl_rl.collect.seed_collector` "
               "now seeds each Ray worker's torch RNG every iteration (seed + worker index) beside the envs"),
    note="fails without the seeding",
)
def test_two_ray_runs_are_bit_identical(tmp_path):
    """Ray workers are fresh processes: without seed_collector seeding their torch RNG each
    iteration, the exploration noise (and every batch) differed between two identical runs,
    and a resumed run could not match an uninterrupted one (tests/test_soak.py)."""
    import ray  # noqa: PLC0415

    from tsl_rl import checkpoint as ckpt_io  # noqa: PLC0415

    weights = []
    for run in ("a", "b"):
        cfg = dataclasses.replace(_resume_cfg(tmp_path / run, 2), collector=CollectorConfig(
            backend="ray", workers=2, ray_cpus_per_worker=0.5, ray_memory_mb=256))
        try:
            train(cfg, _factory())
        finally:
            ray.shutdown()
        weights.append(ckpt_io.load_latest_good(tmp_path / run / "checkpoints")[1]["actor"])
    for k in weights[0]:
        assert torch.equal(weights[0][k], weights[1][k]), k


def test_named_parts_travel_with_copies_and_keep_the_state_dict_keys():
    """ActorCritic names its networks' pieces (tsl_rl.policy.parts) as a plain attribute: a
    deepcopy's or an unpickled copy's parts are that copy's own modules, and the state_dict keys are
    the TorchRL modules' (committed checkpoints load unchanged)."""
    import copy  # noqa: PLC0415
    import pickle  # noqa: PLC0415

    from tsl_rl import checkpoint as ckpt_io  # noqa: PLC0415
    from tsl_rl.policy import parts  # noqa: PLC0415

    ac = ActorCritic(PolicyConfig(hidden=8), 9, _factory()().action_spec)
    actor, critic = ac.actor, ac.critic
    for clone in (copy.deepcopy(actor), pickle.loads(pickle.dumps(actor))):
        mods = {id(m) for m in clone.modules()}
        p = parts(clone)
        assert {id(p.norm), id(p.lstm), id(p.head)} <= mods and not {id(m) for m in actor.modules()} & mods
    assert parts(critic).head.out_features == 1
    committed = ckpt_io.load("results/rabbit_ppo/checkpoint_iter525.pt")  # actor only since 2026-12-22
    full = ActorCritic(PolicyConfig(**committed["config"]["policy"]), 9, _factory()().action_spec)
    assert set(full.actor.state_dict()) == set(committed["actor"])


def test_sequence_is_the_step_over_segments():
    """ActorCritic.sequence (the loss's recurrent-mode forward) gives, over collected segments
    restarted from their stored states, the collection step's locs and log-probs and the critic
    pass's values; and the PPO loss on that batch sees a ratio of 1 at the collecting weights."""
    factory = TrainingEnvFactory(EnvFactory("rabbit", num_worlds=3, episode_steps=20), POLICY)
    ac = ActorCritic(POLICY, 9, factory().action_spec)
    for norm in ac.normalizers():
        norm.update(torch.randn(200, 9) * 2 + 0.5)
    torch.manual_seed(3)
    col = make_collector(CollectorConfig(), factory, ac.collection_policy(), frames_per_batch=3 * 60,
                         total_frames=3 * 60)
    data = next(iter(col)).reshape(-1, 60)
    col.shutdown()
    ac.critic_pass(data)
    segs = data.reshape(-1, 15)  # segments that start mid-episode, from the stored states
    out = ac.sequence(segs.clone().exclude("loc", "scale", "action_log_prob", "state_value"))
    torch.testing.assert_close(out["loc"], segs["loc"], rtol=1e-5, atol=1e-6)
    torch.testing.assert_close(out["state_value"], segs["state_value"], rtol=1e-5, atol=1e-5)
    ppo = PPO(PPOConfig(), ac)
    with torch.no_grad():
        ppo.gae_given_values(segs)
        loss = ppo.loss(segs)
    assert float(loss["kl_approx"].abs()) < 1e-6 and float(loss["clip_fraction"]) == 0.0
