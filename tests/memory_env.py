"""A recurrent-memory task: a cue in {-1, 1} is shown at the first step only; every later step
pays -(a - cue)^2. A memoryless policy can do no better than a = 0 (reward -1 per step)."""

import torch
from tensordict import TensorDict
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase


class CueEnv(EnvBase):
    def __init__(self, num_envs: int = 64, horizon: int = 8):
        super().__init__(device="cpu", batch_size=torch.Size([num_envs]))
        n = num_envs
        self.horizon = horizon
        self.observation_spec = Composite(observation=Unbounded(shape=(n, 2)), shape=(n,))
        self.action_spec = Bounded(low=-1.0, high=1.0, shape=(n, 1))
        self.reward_spec = Unbounded(shape=(n, 1))
        self.full_done_spec = Composite(done=Categorical(2, shape=(n, 1), dtype=torch.bool),
                                        terminated=Categorical(2, shape=(n, 1), dtype=torch.bool),
                                        truncated=Categorical(2, shape=(n, 1), dtype=torch.bool), shape=(n,))
        self.cue = torch.ones(n, 1)
        self.t = torch.zeros(n, 1)
        self.gen = torch.Generator().manual_seed(0)

    def _set_seed(self, seed):
        self.gen.manual_seed(int(seed))

    def _obs(self):
        shown = torch.where(self.t == 0, self.cue, torch.zeros_like(self.cue))
        return torch.cat([shown, self.t / self.horizon], -1)

    def _reset(self, td=None, **kw):
        n = self.batch_size[0]
        mask = torch.ones(n, dtype=torch.bool)
        if td is not None and "_reset" in td.keys():
            mask = td["_reset"].reshape(n)
        new_cue = torch.randint(0, 2, (n, 1), generator=self.gen).float() * 2 - 1
        self.cue = torch.where(mask[:, None], new_cue, self.cue)
        self.t = torch.where(mask[:, None], torch.zeros_like(self.t), self.t)
        z = torch.zeros(n, 1, dtype=torch.bool)
        return TensorDict(observation=self._obs(), done=z, terminated=z, truncated=z.clone(), batch_size=[n])

    def _step(self, td):
        a = td["action"].clamp(-1, 1)
        reward = torch.where(self.t > 0, -(a - self.cue) ** 2, torch.zeros_like(a))
        self.t = self.t + 1
        trunc = self.t >= self.horizon
        z = torch.zeros_like(trunc)
        return TensorDict(observation=self._obs(), reward=reward, done=trunc, terminated=z, truncated=trunc,
                          batch_size=self.batch_size)
