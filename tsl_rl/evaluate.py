"""Scenario rollouts -> metrics. Works on any env with the TaskSpaceEnv contract."""

import numpy as np
import torch

from tsl_rl.observation import walking_direction


def rollout(env, policy, n_steps: int, seed: int | None = None, stop_on_done: bool = True) -> dict:
    """Run `policy` (TensorDict -> TensorDict with "action") for up to n_steps HL steps.

    Returns numpy arrays stacked over time, shape (T, N, ...): observation, action, reward,
    done, terminated, and every info/* and reward_terms/* entry (keys "info/<k>", "terms/<k>").
    Worlds are not reset when done; with stop_on_done the rollout ends at the first done.
    """
    if seed is not None:
        env.set_seed(seed)
    td = env.reset()
    logs: dict[str, list] = {}
    with torch.no_grad():
        for _ in range(n_steps):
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
            td = nxt
    return {k: np.stack(v) for k, v in logs.items()}


def windowed_speed(base_pos, dt: float, window: int, alpha):
    """Average base speed along the slope over `window` steps, from base positions (T, N, 3).

    Returns (T - window, N) [m/s]: entry k is (p[k + window] - p[k]) . d / (window dt).
    """
    d = walking_direction(alpha)
    delta = base_pos[window:] - base_pos[:-window]
    return np.sum(delta * d, axis=-1) / (window * dt)


def speed_tracking(logs: dict, dt: float, window: int, alpha, v_des, last_seconds: float = 5.0) -> dict:
    """Speed error over the last `last_seconds`, recomputed from base positions."""
    v = windowed_speed(logs["info/base_pos"], dt, window, alpha)
    n_last = int(round(last_seconds / dt))
    err = v[-n_last:] - v_des
    return {"mean_abs_err": np.mean(np.abs(err), axis=0), "max_abs_err": np.max(np.abs(err), axis=0),
            "mean_speed": np.mean(v[-n_last:], axis=0)}
