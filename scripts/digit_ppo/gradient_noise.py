"""Gradient noise scale of a training run's PPO batch, measured at fixed weights (McCandlish et al.
2018, "An Empirical Model of Large-Batch Training", appendix A): how many samples per step the
actor's gradient needs before more stop helping.

    OMP_NUM_THREADS=1 python scripts/digit_ppo/gradient_noise.py FULL_CHECKPOINT [SEED] [PERMS] [BATCHES]

Loads a full checkpoint (actor, critic, the run's PPO and policy config; its run's recipe.json
(recipe_of) gives the training env), collects one batch the way the trainer does
(one iteration's worlds x steps_per_iter with the stochastic actor, the single collector, seed
SEED, default 12345), computes the critic's values and GAE as PPO.update does, and cuts the batch
into the update's segments. For each minibatch size b (segments), PERMS (default 4) random
partitions into minibatches give the actor's PPO-objective gradients g_i at the checkpoint's
weights (no optimizer step between them, unlike the trainer's logged grad_sq_est, whose minibatch
gradients are taken after each step), with the advantages normalised once over the whole batch
(the trainer normalises per minibatch; that makes each g_i a nonlinear function of its samples,
and the estimates below assume minibatch gradients that average to the batch's). With
B_small = b x segment length and B_big the whole batch:
    |G|^2 ~ (B_big |g_big|^2 - B_small mean|g_i|^2) / (B_big - B_small)
    tr(S) ~ (mean|g_i|^2 - |g_big|^2) / (1 / B_small - 1 / B_big)
    B_simple = tr(S) / |G|^2   [samples]
Prints one line per b (each partition's estimates averaged) and the pooled B_simple. That split
treats segments as independent; samples of one trajectory are not (the estimate came out below
zero, with a small spread, for the Rabbit). With BATCHES >= 2 it also collects that many
independent batches (seeds SEED, SEED + 1, ...) and estimates from their whole-batch gradients g_k:
one batch's noise tr = sum |g_k - mean|^2 / (K - 1), |G|^2 ~ |mean|^2 - tr / K, and the noise scale
B_noise = B tr / |G|^2 in samples, correlations included.
"""

import json
import sys
from pathlib import Path

import numpy as np
import torch

from envs import EnvFactory
from tsl_rl import checkpoint as ckpt_io
from tsl_rl.collect import CollectorConfig, make_collector, seed_collector
from tsl_rl.experiment import env_kwargs
from tsl_rl.policy import ActorCritic, PolicyConfig
from tsl_rl.ppo import PPO, PPOConfig, gradient_noise
from tsl_rl.train import TrainingEnvFactory


def recipe_of(path: Path) -> dict:
    """The run's recipe.json: beside the checkpoint, one folder up (a run dir's checkpoints/), or in
    the results/ twin of a snapshots/ folder."""
    twin = Path(*("results" if p == "snapshots" else p for p in path.parent.parts))
    for folder in (path.parent, path.parent.parent, twin):
        if (folder / "recipe.json").is_file():
            return json.loads((folder / "recipe.json").read_text())
    raise FileNotFoundError(f"no recipe.json beside {path} or one folder up")


def actor_gradients(ppo: PPO, segs, order, b: int) -> list[torch.Tensor]:
    out = []
    for start in range(0, len(order) - b + 1, b):  # full minibatches only
        mb = segs[order[start:start + b]]
        loss = ppo.loss(mb)["loss_objective"]
        ppo.optim.zero_grad(set_to_none=True)
        loss.backward()
        out.append(torch.cat([p.grad.reshape(-1) for p in ppo.actor_params if p.grad is not None]).double())
    ppo.optim.zero_grad(set_to_none=True)
    return out


def main(path: str, seed: int = 12345, perms: int = 4, batches: int = 0) -> None:
    torch.set_num_threads(1)
    path = Path(path)
    ck = ckpt_io.load(path)
    if "critic" not in ck or "config" not in ck:
        raise ValueError(f"{path}: a full checkpoint (actor, critic, config) is needed, got keys {sorted(ck)}")
    rec = recipe_of(path)
    tcfg = ck["config"]
    pcfg, ppo_cfg = PolicyConfig(**tcfg["policy"]), PPOConfig(**tcfg["ppo"])
    train_env = {k: v for k, v in env_kwargs(rec["train_env"]).items() if k != "robot"}
    workers = tcfg["collector"]["workers"] if tcfg["collector"]["backend"] != "single" else 1
    worlds = train_env["num_worlds"] * workers  # one iteration's worlds in one env
    env_fn = TrainingEnvFactory(EnvFactory(rec["env"], **{**train_env, "num_worlds": worlds}), pcfg)
    probe = env_fn()
    ac = ActorCritic(pcfg, probe.observation_spec["observation"].shape[-1], probe.action_spec)
    probe.close()
    ac.actor.load_state_dict(ck["actor"])
    ac.critic.load_state_dict(ck["critic"])
    steps = tcfg["steps_per_iter"]
    budget = int(np.ceil(steps / max(1, train_env.get("episode_steps", steps)))) + 1
    ppo = PPO(ppo_cfg, ac, shifted_budget=budget)
    L = min(ppo_cfg.segment_length, steps)

    def collect(collection_seed: int):
        """One trainer-like batch as segments, with its advantages normalised over the batch."""
        torch.manual_seed(collection_seed)
        collector = make_collector(CollectorConfig(backend="single"), env_fn,
                                   ac.collection_policy(collect_critic=False), worlds * steps,
                                   total_frames=worlds * steps)
        seed_collector(collector, collection_seed)
        data = next(iter(collector))
        collector.shutdown()
        ac.critic_pass(data)
        with torch.no_grad():
            ppo.gae_given_values(data)
        if ppo_cfg.normalize_advantage:  # once over the whole batch, not per minibatch (see the docstring)
            adv = data["advantage"]
            data["advantage"] = (adv - adv.mean()) / adv.std().clamp_min(1e-8)
        return data[..., :data.shape[-1] // L * L].reshape(-1, L)

    ppo.loss.normalize_advantage = False
    segs = collect(seed)
    n = segs.shape[0]
    print(f"{path.name}: iteration {ck.get('iteration')}, batch {worlds} worlds x {steps} steps = {n * L} samples in "
          f"{n} segments of {L}; the run's minibatch {ppo_cfg.minibatch_segments} segments; collection seed {seed}")
    pooled_g, pooled_t = [], []
    for b in sorted({s for s in (4, 8, 16, 32, ppo_cfg.minibatch_segments) if s <= n // 2}):
        gs, ts = [], []
        for _ in range(perms):
            grads = actor_gradients(ppo, segs, torch.randperm(n), b)
            est = gradient_noise([(g, b * L) for g in grads])  # the trainer's estimator, at fixed weights
            gs.append(est["grad_sq_est"])
            ts.append(est["grad_trace_cov_est"])
        g2, tr = float(np.mean(gs)), float(np.mean(ts))
        pooled_g += gs
        pooled_t += ts
        ratio = f"{tr / g2:,.0f}" if g2 > 0 else "undefined (|G|^2 <= 0)"
        print(f"  minibatch {b:3d} segments ({b * L:5d} samples, {len(grads)} per partition): |G|^2 {g2:.4g} "
              f"(spread {np.std(gs):.2g}), tr(S) {tr:.4g}, B_simple {ratio}")
    g2, tr = float(np.mean(pooled_g)), float(np.mean(pooled_t))
    print(f"  pooled: |G|^2 {g2:.4g} +- {np.std(pooled_g) / np.sqrt(len(pooled_g)):.2g}, tr(S) {tr:.4g}, "
          f"B_simple {tr / g2:,.0f} samples" if g2 > 0 else f"  pooled: |G|^2 {g2:.4g} <= 0: B_simple undefined")
    if batches < 2:
        return
    # across independent batches: each batch's whole gradient g_k (B = n L samples); their spread
    # holds the samples' correlations within trajectories, which the minibatch split assumes away
    gk = [actor_gradients(ppo, segs, torch.arange(n), n)[0]]
    for k in range(1, batches):
        gk.append(actor_gradients(ppo, collect(seed + k), torch.arange(n), n)[0])
    g = torch.stack(gk)

    def noise(x):  # tr of one batch gradient's covariance, from the batches' spread
        return float(((x - x.mean(0)) ** 2).sum(-1).sum() / (len(x) - 1))

    def g2_of(x):
        return float(x.mean(0).pow(2).sum()) - noise(x) / len(x)

    var, g2 = noise(g), g2_of(g)
    # jackknife standard error of |G|^2 over the batches (needs 3 or more)
    jk = [g2_of(torch.cat([g[:i], g[i + 1:]])) for i in range(batches)] if batches >= 3 else [g2]
    se = float(np.sqrt((batches - 1) / batches * np.sum((np.array(jk) - np.mean(jk)) ** 2)))
    b = n * L
    print(f"  across {batches} independent batches (seeds {seed}..{seed + batches - 1}): |G|^2 {g2:.4g} +- {se:.2g} "
          f"(jackknife), one batch's "
          f"noise tr {var:.4g} (tr(S) / B = {var:.4g}: tr(S) {var * b:.4g}), "
          + (f"B_noise = B tr / |G|^2 = {b * var / g2:,.0f} samples, signal / noise per batch {g2 / var:.3g}"
             if g2 > 0 else "|G|^2 <= 0: the batch gradients are noise at this B"))


if __name__ == "__main__":
    if not 2 <= len(sys.argv) <= 5:
        raise SystemExit(f"usage: gradient_noise.py FULL_CHECKPOINT [SEED] [PERMS] [BATCHES]; got {sys.argv[1:]}")
    main(sys.argv[1], *(int(a) for a in sys.argv[2:]))
