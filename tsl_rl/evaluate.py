"""The trainer's periodic evaluation (evaluate_policy: a deterministic rollout -> return, falls,
speed RMSEs). The evaluation toolkit it used to hold is split by concern: rollouts and scenario
events in tsl_rl.rollout, metrics in tsl_rl.metrics, episode tables and CSV in tsl_rl.tables,
scenario grids in tsl_rl.cells; their names are re-exported here for existing callers."""

import numpy as np
import torch

from tsl_rl.cells import run_cells
from tsl_rl.metrics import (
    gait_diagnostics,
    mean_ci95,
    settled_mask,
    speed_rmse,
    speed_tracking,
    tracking_rmse,
    until_fall,
    windowed_speed,
)
from tsl_rl.rollout import PushAtPhase, rollout
from tsl_rl.tables import episode_table, file_sha256, read_table, write_table

__all__ = ["PushAtPhase", "episode_table", "evaluate_policy", "file_sha256", "gait_diagnostics", "mean_ci95",
           "read_table", "rollout", "run_cells", "settled_mask", "speed_rmse", "speed_tracking", "tracking_rmse",
           "until_fall", "windowed_speed", "write_table"]


def evaluate_policy(env, actor, n_steps: int, seed: int, settle_steps: int = 25, callback=None) -> dict:
    """Deterministic rollout of `actor` (mean action) in `env` (with InitTracker and primers).

    Returns mean episode return over worlds, falls (worlds that terminated), and, for envs with
    info/v_avg and info/v_des, the speed RMSE of e_vx = v_avg - v_d over the steps before each
    world's first fall [m/s] (worst world): `speed_rmse` over every step, `speed_rmse_settled`
    without the first settle_steps (25 HL steps = 0.75 s) after each command change, where even
    a perfect step in speed shows as error while the T-long average catches up;
    `speed_rmse_penalized` pools every step of every world, a fallen world counting as standing
    still (e = -v_d) from its fall on (the measure that compares policies that fall).
    `per_world`: one row per world (return, fell, fall step, its RMSEs) for tables. callback(env,
    td) runs at every step (TorchRL's rollout callback; e.g. rendering).
    """
    from torchrl.envs import ExplorationType, set_exploration_type  # noqa: PLC0415

    env.set_seed(seed)
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        td = env.rollout(n_steps, actor, break_when_any_done=False, callback=callback)
    if td.batch_dims == 1:
        td = td.unsqueeze(0)
    term = td["next", "terminated"].squeeze(-1)
    alive = (torch.cumsum(term.int(), dim=-1) - term.int()) == 0  # steps up to the first fall
    reward = td["next", "reward"].squeeze(-1)
    returns = (reward * alive).sum(-1)
    fell = term.any(-1)
    out = {"return": float(returns.mean()), "falls": int(fell.sum()), "worlds": int(term.shape[0])}
    rows = [{"world": i, "return": float(returns[i]), "fell": bool(fell[i]),
             "fall_step": int(term[i].int().argmax()) if bool(fell[i]) else -1} for i in range(term.shape[0])]
    out["per_world"] = rows
    info = td["next"].get("info", None)
    if info is not None and "v_des" in info.keys():  # TaskSpaceEnv and EndToEndEnv alike
        v_cmd = info["v_des"][..., 0].transpose(0, 1).numpy()  # (T, N)
        e = info["v_avg"][..., 0].transpose(0, 1).numpy() - v_cmd
        tm = term.transpose(0, 1).numpy()
        per = tracking_rmse(e, v_cmd, tm)
        out["speed_rmse"] = float(np.nanmax(per))
        settled = tracking_rmse(e, v_cmd, tm, settle_steps)
        for i, row in enumerate(rows):
            row["speed_rmse"], row["speed_rmse_settled"] = float(per[i]), float(settled[i])
        out["speed_rmse_settled"] = float(np.nanmax(settled)) if np.isfinite(settled).any() else float("nan")
        # every step of every world; after its fall a world counts as standing still (e = -v_d),
        # so an early faller cannot score a small RMSE over its few steps
        fell = np.cumsum(tm.astype(int), axis=0) - tm.astype(int) > 0
        out["speed_rmse_penalized"] = float(np.sqrt(np.mean(np.where(fell, -v_cmd, e) ** 2)))
    return out
