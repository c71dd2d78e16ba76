"""Rollouts of a policy in a batched env, and scenario events during them (pushes). Works on any
env with the TaskSpaceEnv contract (envs/task_space.py)."""

import numpy as np
import torch


def rollout(env, policy, n_steps: int, seed: int | None = None, stop_on_done: bool = True,
            on_step=None, stop_when_all_fell: bool = False) -> dict:
    """Run `policy` (TensorDict -> TensorDict with "action") for up to n_steps HL steps.

    Returns numpy arrays stacked over time, shape (T, N, ...): observation, action, reward,
    done, terminated, and every info/* and reward_terms/* entry (keys "info/<k>", "terms/<k>").
    Worlds are not reset when done; with stop_on_done the rollout ends at the first done; with
    stop_when_all_fell it ends once every world has terminated (a fall) at least once: the steps it
    skips follow only fallen worlds, which the per-episode metrics (episode_table) never read.
    on_step(k, td), if given, runs before HL step k with the TensorDict the policy will read
    (scenario events such as pushes: see PushAtPhase).
    """
    if seed is not None:
        env.set_seed(seed)
    td = env.reset()
    logs: dict[str, list] = {}
    fell_ever = None
    with torch.no_grad():
        for k in range(n_steps):
            if on_step is not None:
                on_step(k, td)
            td = policy(td)
            td = env.step(td)
            nxt = td.get("next")
            rec = {"observation": nxt["observation"], "action": td["action"], "reward": nxt["reward"],
                   "done": nxt["done"], "terminated": nxt["terminated"]}
            rec.update({f"info/{k}": v for k, v in nxt["info"].items()})
            rec.update({f"terms/{k}": v for k, v in nxt["reward_terms"].items()})
            for k, v in rec.items():
                logs.setdefault(k, []).append(v.cpu().numpy().copy())
            if stop_on_done and bool(nxt["done"].any()):
                break
            if stop_when_all_fell:
                term = nxt["terminated"].reshape(nxt["terminated"].shape[0], -1).any(-1)
                fell_ever = term if fell_ever is None else fell_ever | term
                if bool(fell_ever.all()):
                    break
            td = nxt
    return {k: np.stack(v) for k, v in logs.items()}


class PushAtPhase:
    """Scenario event for `rollout(on_step=...)`: a horizontal force at the base of world i,
    forces[i] [N] for durations[i] [s], starting at the first HL step after `after_s` [s] at which
    that world's gait phase has just reached `phase` (phase in [0, 1): time since touchdown / T;
    "just": within one HL step's phase advance, so phase 0 means right after a touchdown).

    `start_s[i]` is the sim time the push started (nan until then). `env` is the TaskSpaceEnv
    (the base env of a TransformedEnv)."""

    def __init__(self, env, forces, durations, phase: float, after_s: float):
        if not 0 <= phase < 1:
            raise ValueError(f"push phase must be in [0, 1), got {phase}")
        n = env.cfg.num_worlds
        self.forces, self.durations = np.broadcast_to(forces, n).astype(float), np.broadcast_to(durations, n)
        if np.any(self.durations < 0):
            raise ValueError(f"push durations must be >= 0 s, got {self.durations}")
        self.env, self.phase, self.after_s = env, phase, after_s
        self.start_s = np.full(n, np.nan)

    def __call__(self, k: int, td) -> None:
        """Start the pushes whose trigger is met at HL step k."""
        phase = td["info", "phase"].view(-1).cpu().numpy()
        t = k * self.env.dt_hl
        window = self.env.dt_hl / self.env.cfg.gait.step_duration  # phase advance per HL step
        reached = (phase >= self.phase) & (phase < self.phase + window)
        for i in np.flatnonzero(np.isnan(self.start_s) & (t >= self.after_s) & reached):
            w = self.env.worlds[i]
            w.set_push([self.forces[i], 0.0, 0.0], w.d.time, float(self.durations[i]))
            self.start_s[i] = w.d.time
