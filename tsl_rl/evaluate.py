"""Scenario rollouts -> metrics. Works on any env with the TaskSpaceEnv contract."""

import csv
import hashlib
import io
import json
import multiprocessing as mp
from pathlib import Path

import numpy as np
import torch

from tsl_rl.io import atomic_write_text
from tsl_rl.observation import walking_direction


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


def settled_mask(v_cmd, settle_steps: int):
    """(T, N) bool: steps at least `settle_steps` after the last change of the command v_cmd."""
    v_cmd = np.asarray(v_cmd)
    since = np.zeros(v_cmd.shape, dtype=int)
    for k in range(1, len(v_cmd)):
        since[k] = np.where(v_cmd[k] == v_cmd[k - 1], since[k - 1] + 1, 0)
    return since >= settle_steps


def speed_rmse(obs, terminated, settle_steps: int = 0, axis: str = "x"):
    """RMSE of e_vx = v_avg - v_d (obs[..., 4]; axis "y": e_vy, obs[..., 5]) per world over the
    steps before its first fall, excluding the first `settle_steps` after each change of that
    axis' command. obs (T, N, 9) (the TaskSpaceEnv observation), terminated (T, N). Digit's
    observation mirrors the lateral quantities with the stance leg (envs/digit_env.py), so v_y^d
    flips sign at each touchdown: axis "y" detects command changes on |v_y^d| (the error's square
    is mirror-invariant; a reversal to the same magnitude goes unnoticed)."""
    if axis not in ("x", "y"):
        raise ValueError(f"axis must be 'x' or 'y', got {axis!r}")
    if axis == "x":
        return tracking_rmse(obs[..., 4], obs[..., 6], terminated, settle_steps)
    return tracking_rmse(obs[..., 5], np.abs(obs[..., 7]), terminated, settle_steps)


def tracking_rmse(error, command, terminated, settle_steps: int = 0):
    """Per-world RMSE of `error` (T, N) over the steps before each world's first fall, without
    the first settle_steps after each change of `command` (T, N). Any env: e.g. error =
    info/v_avg - info/v_des along x."""
    term = np.asarray(terminated, dtype=int)
    alive = (np.cumsum(term, axis=0) - term) == 0
    use = alive & settled_mask(command, settle_steps)
    e = np.asarray(error)
    return np.array([np.sqrt(np.mean(e[use[:, i], i] ** 2)) if use[:, i].any() else np.nan
                     for i in range(e.shape[1])])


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


def file_sha256(path) -> str:
    """sha256 of a file (hex); raises FileNotFoundError naming a missing file."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"checkpoint {path} does not exist")
    return hashlib.sha256(path.read_bytes()).hexdigest()


def episode_table(logs: dict, dt: float, settle_steps: int, params: dict, checkpoint=None) -> list[dict]:
    """One row per world (episode) of a TaskSpaceEnv rollout (tsl_rl.evaluate.rollout logs):
    `params` (scenario parameters), checkpoint name and sha256 (first 12 hex digits), speed RMSE
    of v_x and v_y before the fall without the first settle_steps after command changes [m/s],
    fell, time of the fall [s] (nan if none), |L_CoM| mean and max before the fall [kg m^2/s]."""
    term = logs["terminated"][..., 0].astype(bool)
    alive = (np.cumsum(term, axis=0) - term) == 0
    obs = logs["observation"]
    rx, ry = speed_rmse(obs, term, settle_steps, "x"), speed_rmse(obs, term, settle_steps, "y")
    L = np.abs(logs["info/L_com"][..., 0]) if "info/L_com" in logs else None
    ck = {"checkpoint": Path(checkpoint).name, "checkpoint_sha256": file_sha256(checkpoint)[:12]} if checkpoint else {}
    rows = []
    for i in range(term.shape[1]):
        fell = bool(term[:, i].any())
        row = {**params, "world": i, **ck, "steps": int(alive[:, i].sum()), "rmse_vx": float(rx[i]),
               "rmse_vy": float(ry[i]), "fell": int(fell),
               "t_fall_s": float((np.argmax(term[:, i]) + 1) * dt) if fell else float("nan")}
        if L is not None:
            row["L_com_abs_mean"] = float(L[alive[:, i], i].mean())
            row["L_com_abs_max"] = float(L[alive[:, i], i].max())
        rows.append(row)
    return rows


def write_table(path, rows: list[dict]) -> None:
    """Rows of scalars -> CSV (atomic); the header is the first row's keys."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    atomic_write_text(path, buf.getvalue())


def read_table(path) -> list[dict]:
    """write_table's CSV back: rows of dicts, numbers as floats, other text kept; a clear error
    when the file is missing."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"table {path} does not exist")

    def value(text: str):
        try:
            return float(text)
        except ValueError:
            return text

    with path.open() as f:
        return [{k: value(v) for k, v in r.items()} for r in csv.DictReader(f)]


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


def gait_diagnostics(logs: dict, dt: float, step_duration: float, ticks_per_step: int,
                     settle_steps: int = 25) -> list[dict]:
    """Per world, over the HL steps before its first fall: touchdowns; step length (base travel
    between touchdowns [m]) and step duration [s] as mean and std; largest stance slip [m];
    torque-saturation fraction of LL ticks; non-foot-contact ticks; variance of v_avg_x about its
    command where the command has been constant for settle_steps [m^2/s^2].
    Touchdown instants come from info/phase: (k + 1) dt - phase_k T at the first HL step k of a
    step. Needs TaskSpaceEnv info keys (DigitEnv's: max_slip_m is then nan)."""
    term = logs["terminated"][..., 0].astype(bool)
    alive = (np.cumsum(term, axis=0) - term) == 0
    steps, phase = logs["info/step_count"][..., 0], logs["info/phase"][..., 0]
    base_x = logs["info/base_pos"][..., 0]
    settled = settled_mask(logs["observation"][..., 6], settle_steps) & alive
    e = logs["info/v_avg"][..., 0] - logs["observation"][..., 6]
    out = []
    for i in range(term.shape[1]):
        a = alive[:, i]
        new_step = np.r_[False, steps[1:, i] > steps[:-1, i]] & a
        k = np.flatnonzero(new_step)
        t_td = (k + 1) * dt - phase[k, i] * step_duration
        dur, length = np.diff(t_td), np.abs(np.diff(base_x[k, i]))
        n_alive = int(a.sum())
        out.append({"world": i, "touchdowns": int(len(k)),
                    "step_length_mean_m": float(length.mean()) if len(length) else np.nan,
                    "step_length_std_m": float(length.std()) if len(length) else np.nan,
                    "step_duration_mean_s": float(dur.mean()) if len(dur) else np.nan,
                    "step_duration_std_s": float(dur.std()) if len(dur) else np.nan,
                    "max_slip_m": float(logs["info/slip"][a, i, 0].max()) if n_alive and "info/slip" in logs
                    else np.nan,  # the planar envs' stance slip; Digit's env has none
                    "saturated_tick_fraction": float(logs["info/saturated"][a, i, 0].sum()
                                                     / max(1, n_alive * ticks_per_step)),
                    "non_foot_contact_ticks": int(logs["info/non_foot_contact"][a, i, 0].sum()),
                    "speed_var_settled": float(np.var(e[settled[:, i], i])) if settled[:, i].any() else np.nan})
    return out


def mean_ci95(x, n_boot: int = 2000, seed: int = 0) -> tuple[float, float, float]:
    """(mean, low, high): the mean of the finite entries of x and its 95 % percentile-bootstrap
    interval (episodes or seeds as the resampled units; (mean, nan, nan) for fewer than 2)."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if len(x) == 0:
        return float("nan"), float("nan"), float("nan")
    if len(x) < 2:
        return float(x.mean()), float("nan"), float("nan")
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, len(x), size=(n_boot, len(x)))].mean(axis=1)
    return float(x.mean()), float(np.percentile(means, 2.5)), float(np.percentile(means, 97.5))


def until_fall(x, terminated):
    """Copy of x (T, N) with the steps after each world's fall set to nan (for plots: a fallen
    robot's state is not walking data). terminated (T, N)."""
    term = np.asarray(terminated, dtype=int)
    after = (np.cumsum(term, axis=0) - term) > 0
    out = np.array(x, dtype=float)
    out[after] = np.nan
    return out


def _init_cell_worker() -> None:
    torch.set_num_threads(1)


def run_cells(fn, cells: list[dict], workers: int = 1, cache=None, key: dict | None = None,
              on_done=None) -> list:
    """fn(**cell) for every cell of a scenario grid, in `workers` processes; results in cell order.

    fn must be a module-level function returning JSON-serializable results (rows of scalars; nan
    allowed). Each cell must be independent of the others (its own env and seed), so the results
    do not depend on `workers` or on the order cells finish. With `cache` (a path), every finished
    cell's result is kept there (JSON lines, full float precision, rewritten atomically) under
    `key` (the grid's settings and checkpoint hash): a rerun with the same key skips the cells
    already done, so an interrupted grid resumes where it stopped and ends with exactly the
    results of an uninterrupted run. A cache written under another key is an error that names it.
    on_done(index, cell, result), if given, runs in this process as each cell finishes."""
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    key = json.loads(json.dumps(key or {}))
    done: dict[int, object] = {}
    if cache is not None and Path(cache).exists():
        lines = Path(cache).read_text().splitlines()
        head = json.loads(lines[0]) if lines else {}
        if head.get("key") != key:
            raise ValueError(f"cache {cache} was written for other settings ({head.get('key')}), not {key}; "
                             f"delete it or write to another folder")
        for line in lines[1:]:
            rec = json.loads(line)
            if rec["cell"] == json.loads(json.dumps(cells[rec["index"]])):
                done[rec["index"]] = rec["result"]

    def keep(i, result):
        done[i] = result
        if on_done is not None:
            on_done(i, cells[i], result)
        if cache is not None:
            text = "\n".join([json.dumps({"key": key})] + [json.dumps({"index": j, "cell": cells[j], "result": done[j]})
                                                          for j in sorted(done)])
            atomic_write_text(cache, text + "\n")

    todo = [i for i in range(len(cells)) if i not in done]
    if workers == 1 or len(todo) <= 1:
        for i in todo:
            keep(i, json.loads(json.dumps(fn(**cells[i]))))  # the cache's own round trip: same values either way
    else:
        with mp.get_context("spawn").Pool(min(workers, len(todo)), initializer=_init_cell_worker) as pool:
            pending = {i: pool.apply_async(fn, (), cells[i]) for i in todo}
            while pending:
                for i in [i for i, r in pending.items() if r.ready()]:
                    keep(i, json.loads(json.dumps(pending.pop(i).get())))
                if pending:
                    next(iter(pending.values())).wait(0.5)
    return [done[i] for i in range(len(cells))]
