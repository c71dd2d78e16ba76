"""TorchRL side of the world envs: WorldsEnv = the numpy core (envs/core.py) + EnvBase specs and
TensorDict output. Each env module's docstring holds its own contract."""

import numpy as np
import torch
from tensordict import TensorDict
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from envs.core import SIM_WARNINGS, WorldsCore, validate_common  # noqa: F401  (re-exported)


class WorldsEnv(WorldsCore, EnvBase):
    """Batched TorchRL env over cfg.num_worlds worlds (WorldsCore's state); `_output` turns the
    core's arrays into the TensorDict."""

    def __init__(self, cfg, obs_dim: int, action_low, action_high, window_s: float, device: str = "cpu",
                 model=None):
        """model: the robot's compiled MjModel if the subclass already built it (else compiled here)."""
        EnvBase.__init__(self, device=device, batch_size=torch.Size([cfg.num_worlds]))
        self._init_core(cfg, obs_dim, action_low, action_high, window_s, model)
        self._make_specs(cfg.num_worlds, obs_dim)

    def _make_specs(self, n, obs_dim):
        f32, dev = torch.float32, self.device
        na = len(self.low)
        self.action_spec = Bounded(low=torch.tensor(self.low, dtype=f32).expand(n, na),
                                   high=torch.tensor(self.high, dtype=f32).expand(n, na),
                                   shape=(n, na), dtype=f32, device=dev)
        self.observation_spec = Composite(
            observation=Unbounded(shape=(n, obs_dim), dtype=f32, device=dev),
            reward_terms=Composite({k: Unbounded(shape=(n, 1), dtype=f32, device=dev)
                                    for k in self.REWARD_TERMS}, shape=(n,), device=dev),
            info=Composite({k: Unbounded(shape=(n, d), dtype=f32, device=dev)
                            for k, d in self.INFO_KEYS.items()}, shape=(n,), device=dev),
            shape=(n,), device=dev)
        self.reward_spec = Unbounded(shape=(n, 1), dtype=f32, device=dev)
        self.full_done_spec = Composite(
            done=Categorical(2, shape=(n, 1), dtype=torch.bool, device=dev),
            terminated=Categorical(2, shape=(n, 1), dtype=torch.bool, device=dev),
            truncated=Categorical(2, shape=(n, 1), dtype=torch.bool, device=dev),
            shape=(n,), device=dev)

    # EnvBase's two calls over the core's numpy API: every world env is this thin
    def _reset(self, tensordict=None, **kwargs):
        self._reset_worlds(np.flatnonzero(self._reset_mask(tensordict)))
        return self._output(reward=False)

    def _step(self, tensordict):
        self._advance(*self._checked_action(tensordict))
        return self._output(reward=True)

    def _reset_mask(self, tensordict) -> np.ndarray:
        n = self.cfg.num_worlds
        if tensordict is not None and "_reset" in tensordict.keys():
            return tensordict.get("_reset").reshape(n).cpu().numpy().astype(bool)
        return np.ones(n, dtype=bool)

    def _checked_action(self, tensordict) -> tuple[np.ndarray, np.ndarray]:
        """(clipped action, entries clipped per world); NaN or inf raises naming the worlds."""
        action = tensordict.get("action", None)
        if action is None:
            keys = sorted(map(str, tensordict.keys()))
            raise KeyError(f"{type(self).__name__}.step: the tensordict has no 'action' key; expected a "
                           f"{tuple(self.action_spec.shape)} float tensor (keys: {keys})")
        if action.is_complex() or not (action.is_floating_point() or action.dtype in (torch.int32, torch.int64)):
            raise ValueError(f"{type(self).__name__}.step: 'action' has dtype {action.dtype}; expected a real "
                             "floating-point tensor (a complex action would silently lose its imaginary part)")
        return self._clip_action(action.detach().cpu().numpy().astype(float))

    # ------------------------------------------------------------------ output
    def _output(self, reward: bool):
        dev, f32 = self.device, torch.float32
        n = self.cfg.num_worlds

        def t(x):
            return torch.as_tensor(np.asarray(x), dtype=f32, device=dev)

        terminated, truncated = self._done_arrays()
        out = {
            "observation": t(self.obs),
            "reward_terms": TensorDict({k: t(self.terms[:, j:j + 1]) for j, k in enumerate(self.REWARD_TERMS)},
                                       batch_size=[n], device=dev),
            "info": TensorDict({k: t(v) for k, v in self.info.items()}, batch_size=[n], device=dev),
            "terminated": torch.as_tensor(terminated, device=dev).reshape(n, 1),
            "truncated": torch.as_tensor(truncated, device=dev).reshape(n, 1),
        }
        out["done"] = out["terminated"] | out["truncated"]
        if reward:
            out["reward"] = t(self.terms @ self.weights).reshape(n, 1)
        return TensorDict(out, batch_size=[n], device=dev)
