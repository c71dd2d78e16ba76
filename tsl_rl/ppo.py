"""One PPO update on recurrent sequences: GAE + ClipPPOLoss.

The critic's values come from ActorCritic.critic_pass over the whole batch when it was
collected without the critic (the trainer's collection policy): one step loop of the critic's LSTM
over all rows, cheaper than the recurrent-mode GAE pass it replaces (0.23 vs 0.28 s for 64 x 150
samples, bench/README.md); batches collected with the critic (TorchRL's module chain,
feed-forward nets) keep GAE's own recurrent pass (shifted).

Minibatches are whole trajectory segments of `segment_length` HL steps with the recurrent state
stored at their first step (LSTMModule re-runs them in recurrent mode and splits at is_init).
"""

import copy
import warnings
from dataclasses import dataclass

import torch
from torchrl.modules import set_recurrent_mode
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE

from tsl_rl.policy import ActorCritic


@dataclass(frozen=True)
class PPOConfig:
    """PPO coefficients; sources in docs/sources/ppo_hyperparameters.md."""

    gamma: float = 0.99  # apex, ASLIP-RL, legged_gym (RSS-2020 README: 0.95)
    lmbda: float = 0.95  # apex, ASLIP-RL, roadrunner, legged_gym
    clip_epsilon: float = 0.2  # every peer
    epochs: int = 3  # apex, ASLIP-RL (the CPU learner costs ~0.8 s per epoch of 9600 samples)
    segment_length: int = 50  # HL steps per training sequence (1.5 s)
    minibatch_segments: int = 64  # sequences per minibatch (3200 samples)
    lr: float = 3e-4  # roadrunner Digit, LearningHumanoidWalking
    # linear decay of the learning rate from `lr` at iteration `lr_anneal_start` to `lr_final` at
    # the run's last iteration (Schulman et al. 2017 anneal theirs to 0); lr_final <= 0: constant
    lr_final: float = 0.0
    lr_anneal_start: int = 0  # iteration after which the decay starts (with lr_final > 0)
    adam_eps: float = 1e-6  # RSS-2020, roadrunner
    max_grad_norm: float = 0.5  # per network (LearningHumanoidWalking; apex: 0.05 with lr 1e-4)
    entropy_coeff: float = 0.0  # fixed std: the entropy is constant (RSS-2020, apex: 0)
    critic_coeff: float = 0.5  # torchrl default weighting of the value loss
    target_kl: float = 0.02  # early stop of the epochs (RSS-2020, roadrunner); <= 0 disables
    normalize_advantage: bool = True

    def __post_init__(self):
        if not 0 < self.gamma <= 1 or not 0 <= self.lmbda <= 1:
            raise ValueError(f"gamma must be in (0, 1] and lmbda in [0, 1], got {self.gamma}, {self.lmbda}")
        if self.epochs < 1 or self.segment_length < 1 or self.minibatch_segments < 1:
            raise ValueError("epochs, segment_length and minibatch_segments must be >= 1")
        if self.lr <= 0:
            raise ValueError(f"lr must be > 0, got {self.lr}")
        if self.lr_final > self.lr:
            raise ValueError(f"lr_final must be <= lr ({self.lr}) for a decay, got {self.lr_final}")
        if self.lr_anneal_start < 0:
            raise ValueError(f"lr_anneal_start must be >= 0 (an iteration), got {self.lr_anneal_start}")

    def lr_at(self, iteration: int, iterations: int) -> float:
        """Learning rate of `iteration` (1-based) in a run of `iterations`."""
        if self.lr_final <= 0 or iteration <= self.lr_anneal_start:
            return self.lr
        frac = min(1.0, (iteration - self.lr_anneal_start) / max(1, iterations - self.lr_anneal_start))
        return self.lr + frac * (self.lr_final - self.lr)


# per-step rewards here are O(1) and values O(1 / (1 - gamma)) <= ~100: a squared value error
# above this is a diverging critic (lr 1e6 gave 9e14), not learning
CRITIC_LOSS_WARN = 1e6


class PPO:
    """Owns the loss, the GAE estimator and the optimizer of one ActorCritic. The loss trains its
    `actor` and `critic` modules in recurrent mode (ActorCritic.sequence's computation)."""

    def __init__(self, cfg: PPOConfig, ac: ActorCritic, shifted_budget: int = 2):
        self.cfg, self.ac = cfg, ac
        actor, critic = ac.actor, ac.critic
        self.loss = ClipPPOLoss(actor, critic, clip_epsilon=cfg.clip_epsilon, entropy_coeff=cfg.entropy_coeff,
                                critic_coeff=cfg.critic_coeff, loss_critic_type="l2",
                                normalize_advantage=cfg.normalize_advantage)
        # shifted=True: V(next)[t] == V[t+1] with a recurrent critic (docs/sources/torchrl_gae_recurrent.md)
        self.gae = GAE(gamma=cfg.gamma, lmbda=cfg.lmbda, value_network=critic, shifted=True,
                       shifted_budget=shifted_budget)
        # batches collected without the critic (ac.collection_policy(collect_critic=False)):
        # ac.critic_pass writes the values, states and bootstraps, GAE reads them
        self.gae_given_values = GAE(gamma=cfg.gamma, lmbda=cfg.lmbda, value_network=None)
        self.optim = torch.optim.Adam(self.loss.parameters(), lr=cfg.lr, eps=cfg.adam_eps)
        # actor and critic gradients are clipped separately: with one global norm, a large early
        # value loss scaled the policy gradient down to nothing (KL ~1e-4 per update)
        self.actor_params, self.critic_params = list(actor.parameters()), list(critic.parameters())

    def set_lr(self, lr: float) -> None:
        for g in self.optim.param_groups:
            g["lr"] = lr

    def update(self, data) -> dict:
        """PPO epochs over `data` ([rows, T] with time last). Returns mean metrics."""
        cfg = self.cfg
        if "state_value" not in data.keys():
            if not self.ac.recurrent:  # feed-forward nets are always collected with their critic
                raise ValueError("a batch without state_value needs a recurrent critic (ActorCritic.critic_pass)")
            self.ac.critic_pass(data)
            with torch.no_grad():
                self.gae_given_values(data)
        else:
            with torch.no_grad(), set_recurrent_mode(True):
                self.gae(data)
        L = min(cfg.segment_length, data.shape[-1])
        T = data.shape[-1] // L * L
        segs = data[..., :T].reshape(-1, L)
        n_seg = segs.shape[0]
        stats: dict[str, list] = {}
        stopped_early, skipped = 0.0, 0
        # weights and optimizer state before the update: a non-finite result is rolled back to them
        # before the error, so nothing non-finite can reach a checkpoint
        before = ([p.detach().clone() for p in self.loss.parameters()], copy.deepcopy(self.optim.state_dict()))
        first_grads: list[tuple[torch.Tensor, int]] = []  # the actor's unclipped gradients of the 1st epoch
        for epoch in range(cfg.epochs):
            perm = torch.randperm(n_seg)
            kls = []
            for start in range(0, n_seg, cfg.minibatch_segments):
                mb = segs[perm[start:start + cfg.minibatch_segments]]
                out = self.loss(mb)
                total = sum(v for k, v in out.items() if k.startswith("loss_"))
                self.optim.zero_grad(set_to_none=True)
                total.backward()
                if epoch == 0:
                    first_grads.append((torch.cat([p.grad.reshape(-1) for p in self.actor_params
                                                   if p.grad is not None]), mb.numel()))
                grad = torch.nn.utils.clip_grad_norm_(self.actor_params, cfg.max_grad_norm)
                grad_c = torch.nn.utils.clip_grad_norm_(self.critic_params, cfg.max_grad_norm)
                if not (torch.isfinite(total) and torch.isfinite(grad) and torch.isfinite(grad_c)):
                    skipped += 1  # a non-finite loss or gradient: this minibatch's step is skipped
                    self.optim.zero_grad(set_to_none=True)
                    continue
                self.optim.step()
                for k in ("loss_objective", "loss_critic", "kl_approx", "clip_fraction", "explained_variance"):
                    if k in out.keys():
                        stats.setdefault(k, []).append(float(out[k].detach().mean()))
                stats.setdefault("grad_norm_actor", []).append(float(grad))
                stats.setdefault("grad_norm_critic", []).append(float(grad_c))
                kls.append(float(out["kl_approx"].detach().mean()) if "kl_approx" in out.keys() else 0.0)
            if cfg.target_kl > 0 and sum(kls) / len(kls) > cfg.target_kl:
                stopped_early = 1.0
                break
        if not all(bool(torch.isfinite(p).all()) for p in self.loss.parameters()):
            with torch.no_grad():
                for p, b in zip(self.loss.parameters(), before[0], strict=True):
                    p.copy_(b)
            self.optim.load_state_dict(before[1])
            raise FloatingPointError(f"the PPO update made non-finite weights (lr {self.optim.param_groups[0]['lr']}, "
                                     f"{skipped} minibatch steps skipped for non-finite losses or gradients); the "
                                     f"weights are rolled back and nothing of this iteration is saved: lower the lr")
        metrics = {k: sum(v) / len(v) for k, v in stats.items()}
        if skipped and not stats:
            raise FloatingPointError(f"every minibatch of the PPO update had a non-finite loss or gradient "
                                     f"({skipped}); the weights are unchanged and nothing of this iteration is saved")
        metrics["nonfinite_steps_skipped"] = float(skipped)
        if metrics.get("loss_critic", 0.0) > CRITIC_LOSS_WARN:
            warnings.warn(f"critic loss {metrics['loss_critic']:.3g} > {CRITIC_LOSS_WARN:g}: a runaway value function "
                          f"(lr {self.optim.param_groups[0]['lr']}?)", RuntimeWarning, stacklevel=2)
        metrics["kl_early_stop"] = stopped_early
        metrics["advantage_abs"] = float(data["advantage"].abs().mean())
        metrics.update(gradient_noise(first_grads))
        return metrics


def gradient_noise(grads: list[tuple[torch.Tensor, int]]) -> dict:
    """The actor's gradient noise (McCandlish et al. 2018, "An Empirical Model of Large-Batch
    Training", appendix A) from the first epoch's minibatch gradients g_i of B_small samples each,
    each taken after the previous minibatches' steps, and their mean, the gradient of the whole
    batch of B_big = n B_small samples:
        |G|^2  ~ (B_big |g_big|^2 - B_small mean|g_i|^2) / (B_big - B_small)
        tr(S)  ~ (mean|g_i|^2 - |g_big|^2) / (1 / B_small - 1 / B_big)
    Logged as grad_sq_est and grad_trace_cov_est; the noise scale B_simple = tr(S) / |G|^2 (in
    samples) is the batch size beyond which more samples per step stop helping. Each iteration's
    estimates are noisy: average both over iterations before dividing. The g_i come after the
    optimizer steps of the minibatches before them, not at one set of weights, which biases |G|^2
    low (Digit's paper3 run: below zero on average); scripts/digit_ppo/gradient_noise.py measures
    at fixed weights. Nan with fewer than 2
    equal minibatches. Reads the gradients only (no effect on the update)."""
    sizes = {b for _, b in grads}
    if len(grads) < 2 or len(sizes) != 1:
        grads = [(g, b) for g, b in grads if b == max(sizes, default=0)]  # a short last minibatch is left out
    if len(grads) < 2:
        return {"grad_sq_est": float("nan"), "grad_trace_cov_est": float("nan")}
    b_small = grads[0][1]
    b_big = b_small * len(grads)
    g = torch.stack([x for x, _ in grads]).double()
    small_sq = float((g * g).sum(-1).mean())
    big_sq = float(g.mean(0).pow(2).sum())
    return {"grad_sq_est": (b_big * big_sq - b_small * small_sq) / (b_big - b_small),
            "grad_trace_cov_est": (small_sq - big_sq) / (1.0 / b_small - 1.0 / b_big)}
