"""The LSTM actor-critic, `ActorCritic`, built from TorchRL modules (seed paper: recurrent net, 2 hidden layers of 128
units for planar robots / 256 for Digit, sigmoid-bounded output scaled to the action bounds,
fixed covariance, input normalization).

Keys: the actor reads "observation" and writes "loc", "scale", "action", "action_log_prob"; its
recurrent state is ("rs_h_a", "rs_c_a"); the critic's is ("rs_h_c", "rs_c_c") and it writes
"state_value". Input normalization is a module inside both networks (running mean/std buffers),
so it travels with the weights to every worker (multiprocess and Ray alike) and is saved in
checkpoints; its statistics are updated by the learner after each PPO update, never during one.
"""

import math
from dataclasses import dataclass
from typing import NamedTuple

import torch
from tensordict.nn import AddStateIndependentNormalScale, TensorDictModule, TensorDictModuleBase, TensorDictSequential
from torch import nn
from torchrl.envs.utils import ExplorationType, exploration_type
from torchrl.modules import MLP, IndependentNormal, LSTMModule, ProbabilisticActor, ValueOperator, set_recurrent_mode
from torchrl.modules.utils import get_primers_from_module


@dataclass(frozen=True)
class PolicyConfig:
    """Network shape and exploration noise."""

    hidden: int = 128  # LSTM units per layer (paper: 128 planar, 256 Digit)
    layers: int = 2  # stacked LSTM layers (paper: 2 hidden layers)
    recurrent: bool = True  # False: a ReLU MLP of the same width (ablations, memory test)
    std_fraction: float = 0.1  # fixed action std as a fraction of each action range
    # linear decay of the fixed std from `std_fraction` at iteration `std_anneal_start` to
    # `std_fraction_final` at the run's last iteration (as PPOConfig's lr); <= 0: constant
    std_fraction_final: float = 0.0
    std_anneal_start: int = 0
    min_std: float = 1e-2  # floor for actions with (near) zero range
    learn_std: bool = False  # paper: fixed covariance
    norm_clip: float = 10.0  # clip normalized observations to +/- this

    def __post_init__(self):
        if self.hidden < 1 or self.layers < 1:
            raise ValueError(f"hidden and layers must be >= 1, got {self.hidden}, {self.layers}")
        if self.std_fraction <= 0:
            raise ValueError(f"std_fraction must be > 0, got {self.std_fraction}")
        if self.std_fraction_final > self.std_fraction:
            raise ValueError(f"std_fraction_final must be <= std_fraction ({self.std_fraction}) for a decay, "
                             f"got {self.std_fraction_final}")
        if self.std_fraction_final > 0 and self.learn_std:
            raise ValueError("std_fraction_final schedules a fixed std; it cannot go with learn_std")
        if self.std_anneal_start < 0:
            raise ValueError(f"std_anneal_start must be >= 0 (an iteration), got {self.std_anneal_start}")

    @property
    def std_scheduled(self) -> bool:
        return self.std_fraction_final > 0

    def std_fraction_at(self, iteration: int, iterations: int) -> float:
        """The fixed std's fraction of the action range at `iteration` (1-based) of `iterations`."""
        if not self.std_scheduled or iteration <= self.std_anneal_start:
            return self.std_fraction
        frac = min(1.0, (iteration - self.std_anneal_start) / max(1, iterations - self.std_anneal_start))
        return self.std_fraction + frac * (self.std_fraction_final - self.std_fraction)


class RunningNorm(nn.Module):
    """Observation normalization with running mean/variance buffers (Welford/Chan merge)."""

    def __init__(self, dim: int, clip: float = 10.0, eps: float = 1e-6):
        super().__init__()
        self.register_buffer("count", torch.zeros((), dtype=torch.float64))
        self.register_buffer("mean", torch.zeros(dim, dtype=torch.float64))
        self.register_buffer("m2", torch.zeros(dim, dtype=torch.float64))
        self.clip, self.eps = clip, eps

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        """Merge the statistics of samples x (..., dim) (non-finite rows are skipped)."""
        x = x.reshape(-1, x.shape[-1]).to(torch.float64)
        x = x[torch.isfinite(x).all(-1)]
        n = x.shape[0]
        if n == 0:
            return
        mean_b, var_b = x.mean(0), x.var(0, unbiased=False)
        total = self.count + n
        delta = mean_b - self.mean
        self.mean += delta * n / total
        self.m2 += var_b * n + delta**2 * self.count * n / total
        self.count.copy_(total)

    def std(self) -> torch.Tensor:
        """Running standard deviation (1 until statistics exist)."""
        if self.count < 2:
            return torch.ones_like(self.mean)
        return torch.sqrt(self.m2 / self.count + self.eps)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """(x - mean) / std, clipped."""
        y = (x - self.mean.to(x.dtype)) / self.std().to(x.dtype)
        return y.clamp(-self.clip, self.clip)


class SigmoidToBounds(nn.Module):
    """loc = low + (high - low) * sigmoid(x): the paper's sigmoid-bounded, scaled output."""

    def __init__(self, low: torch.Tensor, high: torch.Tensor):
        super().__init__()
        self.register_buffer("low", low.clone())
        self.register_buffer("span", (high - low).clone())

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Map the pre-activation to the action box."""
        return self.low + self.span * torch.sigmoid(x)


class Parts(NamedTuple):
    """The pieces of one network of ActorCritic, named (what the fused collection step, the
    learner's critic pass and the exporter run): its input normalizer, its LSTMModule (None for
    a feed-forward net) and its output head (actor: Linear -> SigmoidToBounds -> std; critic: the
    value Linear)."""

    norm: RunningNorm
    lstm: LSTMModule | None
    head: nn.Module


PARTS_ATTR = "tsl_parts"  # a plain attribute (not a submodule): the state_dict keys stay TorchRL's


def parts(net) -> Parts:
    """The named Parts of an actor or critic built by ActorCritic (they travel with deepcopy
    and pickling, so workers' and the learner's copies have them too)."""
    p = net.__dict__.get(PARTS_ATTR)
    if not isinstance(p, Parts):
        raise ValueError(f"{type(net).__name__} was not built by tsl_rl.policy.ActorCritic (no named parts)")
    return p


def _attach(net, norm, core, head):
    net.__dict__[PARTS_ATTR] = Parts(norm, core if isinstance(core, LSTMModule) else None, head)
    return net


def _trunk(cfg: PolicyConfig, obs_dim: int, tag: str, norm: RunningNorm) -> tuple[TensorDictSequential, nn.Module]:
    """Normalize -> LSTM (or MLP) -> embedding key f"emb_{tag}"; returns (trunk, its LSTMModule or MLP)."""
    mods = [TensorDictModule(norm, in_keys=["observation"], out_keys=[f"obs_n_{tag}"])]
    if cfg.recurrent:
        core = LSTMModule(input_size=obs_dim, hidden_size=cfg.hidden, num_layers=cfg.layers,
                          in_keys=[f"obs_n_{tag}", f"rs_h_{tag}", f"rs_c_{tag}"],
                          out_keys=[f"emb_{tag}", ("next", f"rs_h_{tag}"), ("next", f"rs_c_{tag}")])
        mods.append(core)
    else:
        core = MLP(in_features=obs_dim, out_features=cfg.hidden, num_cells=[cfg.hidden] * (cfg.layers - 1),
                   activation_class=nn.ReLU, activate_last_layer=True)
        mods.append(TensorDictModule(core, in_keys=[f"obs_n_{tag}"], out_keys=[f"emb_{tag}"]))
    return TensorDictSequential(*mods), core


def _fixed_std(fraction: float, span: torch.Tensor, min_std: float) -> torch.Tensor:
    return torch.clamp(fraction * span, min=min_std)


def _action_bounds(action_spec) -> tuple[torch.Tensor, torch.Tensor]:
    """(low, high) of one world's action."""
    low = action_spec.space.low.reshape(-1, action_spec.shape[-1])[0].float()
    high = action_spec.space.high.reshape(-1, action_spec.shape[-1])[0].float()
    return low, high


def _networks(cfg: PolicyConfig, obs_dim: int, action_spec):
    """(actor, critic): a ProbabilisticActor (IndependentNormal, sigmoid-bounded mean,
    state-independent std) and a ValueOperator, each with its own trunk and normalizer, their
    Parts attached."""
    low, high = _action_bounds(action_spec)
    act_dim = low.shape[-1]
    std = _fixed_std(cfg.std_fraction, high - low, cfg.min_std)
    norm_a, norm_c = RunningNorm(obs_dim, cfg.norm_clip), RunningNorm(obs_dim, cfg.norm_clip)
    scale = AddStateIndependentNormalScale(act_dim, scale_mapping="exp", make_param=cfg.learn_std)
    with torch.no_grad():  # per-dimension log-std (a buffer when fixed, a Parameter when learned)
        scale.state_independent_scale.copy_(std.log())
    head = nn.Sequential(nn.Linear(cfg.hidden, act_dim), SigmoidToBounds(low, high), scale)
    trunk_a, core_a = _trunk(cfg, obs_dim, "a", norm_a)
    actor_net = TensorDictSequential(trunk_a, TensorDictModule(head, in_keys=["emb_a"], out_keys=["loc", "scale"]))
    actor = ProbabilisticActor(actor_net, in_keys=["loc", "scale"], out_keys=["action"],
                               distribution_class=IndependentNormal, return_log_prob=True)
    trunk_c, core_c = _trunk(cfg, obs_dim, "c", norm_c)
    value = nn.Linear(cfg.hidden, 1)
    critic = TensorDictSequential(trunk_c, ValueOperator(value, in_keys=["emb_c"]))
    with torch.no_grad():  # small initial outputs: mid-range actions, near-zero values
        head[0].weight.mul_(0.01)
        head[0].bias.zero_()
    return _attach(actor, norm_a, core_a, head), _attach(critic, norm_c, core_c, value)


def _lstm_step(lstm: nn.LSTM, x, h, c, reset=None):
    """One step of `lstm` for a batch: x [B, in], state (h, c) [B, layers, H] zeroed where reset
    [B, 1, 1] (as LSTMModule does at is_init outside recurrent mode; None: already reset).
    Returns (y [B, H], h, c)."""
    if reset is not None:
        h, c = torch.where(reset, 0.0, h), torch.where(reset, 0.0, c)
    h, c = h.transpose(0, 1).contiguous(), c.transpose(0, 1).contiguous()  # (layers, B, H)
    y, (h, c) = lstm(x.unsqueeze(1), (h, c))
    return y[:, 0], h.transpose(0, 1), c.transpose(0, 1)


def _actor_step(pa: Parts, x, h, c, reset):
    """The actor's step: (loc, scale, h, c) from observations x [B, obs]."""
    emb, h, c = _lstm_step(pa.lstm.lstm, pa.norm(x), h, c, reset)
    loc, scale = pa.head(emb)
    return loc, scale, h, c


def _critic_step(pc: Parts, x, h, c, reset):
    """The critic's step: (V [B, 1], h, c) from observations x [B, obs]."""
    emb, h, c = _lstm_step(pc.lstm.lstm, pc.norm(x), h, c, reset)
    return pc.head(emb), h, c


def _step(pa: Parts, pc: Parts | None, tensordict):
    """One HL step of the actor (and of the critic unless pc is None) on a collection tensordict
    (any batch shape), in place: "loc", "scale", "action", "action_log_prob" (and "state_value")
    and the ("next", "rs_*") states. Exploration follows tensordict's interaction type (random:
    loc + scale * N(0, 1), as rsample draws it; unset or deterministic/mode/mean: loc)."""
    shape = tensordict.batch_size
    obs = tensordict.get("observation")
    x = obs.reshape(-1, obs.shape[-1])
    reset = tensordict.get("is_init").reshape(-1, 1, 1)

    def state(key):
        t = tensordict.get(key)
        return t.reshape(-1, *t.shape[-2:])

    loc, scale, ha, ca = _actor_step(pa, x, state("rs_h_a"), state("rs_c_a"), reset)
    if exploration_type() == ExplorationType.RANDOM:
        action = loc + torch.empty_like(loc).normal_() * scale
    else:
        action = loc
    log_prob = (-((action - loc) ** 2) / (2 * scale**2) - scale.log() - 0.5 * math.log(2 * math.pi)).sum(-1)
    out = {"loc": loc, "scale": scale, "action": action, "action_log_prob": log_prob,
           ("next", "rs_h_a"): ha, ("next", "rs_c_a"): ca}
    if pc is not None:
        value, hc, cc = _critic_step(pc, x, state("rs_h_c"), state("rs_c_c"), reset)
        out.update({"state_value": value, ("next", "rs_h_c"): hc, ("next", "rs_c_c"): cc})
    for k, v in out.items():
        tensordict.set(k, v.reshape(*shape, *v.shape[1:]))
    return tensordict


class RolloutPolicy(TensorDictModuleBase):
    """What the collectors run: ActorCritic.step as a TensorDict module (made by
    ActorCritic.collection_policy). Only the networks it steps are its submodules, so weight
    updates ship the actor's weights alone when the critic is left to the learner.

    With collect_critic: the same keys and numbers as TensorDictSequential(actor, critic) on one
    step ("loc", "scale", "action", "action_log_prob", "state_value", ("next", "rs_*")), minus the
    intermediate keys ("obs_n_*", "emb_*") that the loss recomputes anyway. Without it (what the
    trainer collects with) the critic stays out of the 33 Hz loop: its values and recurrent states
    are computed by the learner over the whole batch (ActorCritic.critic_pass, the same per-step
    numbers), so a worker runs one LSTM per step instead of two; `learner_keys` names the critic's
    state keys the learner writes (the collectors drop the env's zero copies). It runs the
    parameters of the networks themselves, without the ~10 TensorDict module calls, reshapes and
    key look-ups per step that cost several times the LSTM itself (bench/README.md).
    """

    def __init__(self, actor, critic=None):
        super().__init__()
        self.actor = actor
        self.critic = critic  # None: not shipped to the workers
        pa = parts(actor)
        pc = parts(critic) if critic is not None else None
        if pa.lstm is None or (pc is not None and pc.lstm is None):
            raise ValueError("RolloutPolicy needs recurrent networks (PolicyConfig.recurrent)")
        self._parts = (pa, pc)  # a tuple: not re-registered as submodules
        with_critic = critic is not None
        critic_state = ["rs_h_c", "rs_c_c"]
        self.learner_keys = () if with_critic else tuple(critic_state)
        states = ["rs_h_a", "rs_c_a", *(critic_state if with_critic else [])]
        self.in_keys = ["observation", "is_init", *states]
        self.out_keys = ["loc", "scale", "action", "action_log_prob",
                         *(["state_value"] if with_critic else []), *[("next", k) for k in states]]

    def forward(self, tensordict):
        return _step(*self._parts, tensordict)


class ActorCritic(nn.Module):
    """The HL policy's actor-critic (PolicyConfig: an LSTM, or a ReLU MLP, per network), one
    object for the three computations that run it:

    - `step(td)`: one HL step of the actor (with `critic=True` of the critic too) for a batch of
      worlds, the recurrent state carried in the tensordict and zeroed at "is_init". The
      collectors run it through `collection_policy()`; `critic_pass` loops the same step.
    - `sequence(td)`: both networks over [B, T] segments in recurrent mode (TorchRL's LSTMModule,
      split at is_init, from the state stored at each segment's first step): what the PPO loss
      runs (ClipPPOLoss trains `actor` and `critic`, and calls them in recurrent mode).
    - `critic_pass(data)`: the critic over a batch collected without it, step by step.

    `actor` (a ProbabilisticActor) and `critic` (a ValueOperator chain) are the TorchRL modules
    the loss trains and checkpoints save (their state_dict keys are TorchRL's); their Parts
    (`tsl_rl.policy.parts`) name the normalizer, LSTM and head that `step` runs.
    """

    def __init__(self, cfg: PolicyConfig, obs_dim: int, action_spec):
        super().__init__()
        self.actor, self.critic = _networks(cfg, obs_dim, action_spec)
        # what set_std_fraction / reset_std need (plain attributes: the state_dict keys stay TorchRL's)
        low, high = _action_bounds(action_spec)
        self.__dict__.update(_span=high - low, _min_std=cfg.min_std, _std_fraction=cfg.std_fraction)

    @property
    def recurrent(self) -> bool:
        return parts(self.actor).lstm is not None

    def step(self, tensordict, critic: bool = False):
        """One HL step in place (see RolloutPolicy for the keys); recurrent networks only."""
        if not self.recurrent:
            raise ValueError("ActorCritic.step needs recurrent networks (PolicyConfig.recurrent); "
                             "feed-forward ones run as TensorDictSequential(actor, critic)")
        return _step(parts(self.actor), parts(self.critic) if critic else None, tensordict)

    def sequence(self, tensordict):
        """Actor and critic over [B, T] segments in recurrent mode, in place ("loc", "scale",
        "action", "action_log_prob", "state_value"): the loss's forward."""
        with set_recurrent_mode(True):
            self.actor(tensordict)
            self.critic(tensordict)
        return tensordict

    def collection_policy(self, collect_critic: bool = False):
        """The collectors' policy: `step` as a RolloutPolicy for recurrent nets (the critic left
        to the learner's critic_pass unless collect_critic), else the TorchRL modules in a row
        (critic included)."""
        if self.recurrent:
            return RolloutPolicy(self.actor, self.critic if collect_critic else None)
        return TensorDictSequential(self.actor, self.critic)

    @torch.no_grad()
    def critic_pass(self, data) -> None:
        """The critic over a batch collected without it ([rows, T], time last), in place: "rs_h_c"
        / "rs_c_c" (its recurrent state before each step, zero where is_init, as a collecting
        critic stores them), "state_value" and ("next", "state_value") = V(next observation) with
        the state after the step, so that GAE needs no value network. The per-step computation is
        `step`'s critic, batched over all rows (the states bit-identical to what a single
        Collector's critic stores; the value head runs once over the batch, equal to float
        rounding)."""
        pc = parts(self.critic)
        if pc.lstm is None:
            raise ValueError("critic_pass needs a recurrent critic (PolicyConfig.recurrent); a feed-forward "
                             "critic is collected with the actor")
        rows, T = data.shape
        obs, is_init = data.get("observation"), data.get("is_init")
        if not bool(is_init[:, 0].all()):
            raise ValueError("critic_pass needs rows that start with a reset (is_init at step 0; the collectors' "
                             "reset_at_each_iter): a critic state carried in from an earlier batch was never tracked")
        lstm, value = pc.lstm.lstm, pc.head
        nxt = data.get("next")
        x = pc.norm(obs)  # elementwise: the same numbers as step by step
        reset = is_init.reshape(rows, T, 1, 1)
        h = obs.new_zeros(rows, lstm.num_layers, lstm.hidden_size)  # [B, layers, H], as the batch stores it
        c = torch.zeros_like(h)
        hs, cs = obs.new_empty(rows, T, *h.shape[1:]), obs.new_empty(rows, T, *h.shape[1:])  # before each step
        h_after, c_after = torch.empty_like(hs), torch.empty_like(cs)  # after it
        embs = obs.new_empty(rows, T, lstm.hidden_size)
        for t in range(T):  # step()'s LSTM step, all rows at once
            h, c = torch.where(reset[:, t], 0.0, h), torch.where(reset[:, t], 0.0, c)
            hs[:, t], cs[:, t] = h, c  # as collected: the state the step starts from
            embs[:, t], h, c = _lstm_step(lstm, x[:, t], h, c)
            h_after[:, t], c_after[:, t] = h, c
        state_value = value(embs)
        next_value = torch.empty_like(state_value)
        next_value[:, :-1] = state_value[:, 1:]  # the next observation is the next step's when not done
        ends = nxt.get("done").squeeze(-1).clone()
        ends[:, -1] = True  # the bootstrap of the batch's last step
        r, t_end = ends.nonzero(as_tuple=True)
        # V(next obs) with the state after the step, where the episode ended or the batch does
        y, _, _ = _lstm_step(lstm, pc.norm(nxt.get("observation")[r, t_end]), h_after[r, t_end], c_after[r, t_end])
        next_value[r, t_end] = value(y)
        data.set("rs_h_c", hs)  # (rows, T, layers, H)
        data.set("rs_c_c", cs)
        data.set("state_value", state_value)
        nxt.set("state_value", next_value)

    def normalizers(self) -> list[RunningNorm]:
        """The RunningNorm modules of both networks (updated together by the learner)."""
        return [parts(self.actor).norm, parts(self.critic).norm]

    def primers(self):
        """TensorDictPrimer transforms for the recurrent states (None for feed-forward nets)."""
        return get_primers_from_module(TensorDictSequential(self.actor, self.critic))

    def std_log(self) -> float:
        """Mean log-std of the actor (for logging)."""
        return float(parts(self.actor).head[2].state_independent_scale.mean())

    def set_std_fraction(self, fraction: float) -> None:
        """Set the actor's fixed std to `fraction` of each action range (floored at min_std), as
        PolicyConfig.std_fraction_at schedules it."""
        scale = parts(self.actor).head[2].state_independent_scale
        with torch.no_grad():
            scale.copy_(_fixed_std(fraction, self._span, self._min_std).log().to(scale))

    def reset_std(self) -> None:
        """Set the actor's log-std to the one its PolicyConfig gives (std_fraction, min_std): a
        fixed std loaded from a checkpoint of another std_fraction is replaced by this config's."""
        self.set_std_fraction(self._std_fraction)
