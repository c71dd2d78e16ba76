"""Metrics of rollout logs (tsl_rl.rollout.rollout): speed tracking (windowed speed, settled
and per-world RMSE), gait diagnostics, bootstrap intervals, and masking after a fall."""

import numpy as np

from tsl_rl.observation import walking_direction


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


def speed_rmse(logs: dict, settle_steps: int = 0, axis: str = "x"):
    """RMSE of v_avg - v_d per world over the steps before its first fall, without the first
    `settle_steps` after each change of that axis' command. Both come from the env's info, never
    from the observation (which may carry observation noise, or Digit's stance mirroring):
    info/v_avg is the base-position velocity window, info/v_des the command, in the world frame
    (x: along the slope; y: lateral). logs: tsl_rl.rollout.rollout's (T, N, ...) arrays with
    terminated, info/v_avg and info/v_des."""
    if axis not in ("x", "y"):
        raise ValueError(f"axis must be 'x' or 'y', got {axis!r}")
    k = 0 if axis == "x" else 1
    v_des = logs["info/v_des"][..., k]
    return tracking_rmse(logs["info/v_avg"][..., k] - v_des, v_des, logs["terminated"][..., 0], settle_steps)


def commanded_speed(logs: dict):
    """(T, N) the commanded forward speed v_x^d of each step, from the env's info."""
    return logs["info/v_des"][..., 0]


def alive_mask(terminated):
    """(T, N) bool: the steps up to each world's first fall, the fall step included (its last
    walking data). terminated (T, N)."""
    term = np.asarray(terminated, dtype=int)
    return (np.cumsum(term, axis=0) - term) == 0


def tracking_rmse(error, command, terminated, settle_steps: int = 0):
    """Per-world RMSE of `error` (T, N) over the steps before each world's first fall, without
    the first settle_steps after each change of `command` (T, N). Any env: e.g. error =
    info/v_avg - info/v_des along x."""
    use = alive_mask(terminated) & settled_mask(command, settle_steps)
    e = np.asarray(error)
    return np.array([np.sqrt(np.mean(e[use[:, i], i] ** 2)) if use[:, i].any() else np.nan
                     for i in range(e.shape[1])])


def gait_diagnostics(logs: dict, dt: float, step_duration: float, ticks_per_step: int,
                     settle_steps: int = 25) -> list[dict]:
    """Per world, over the HL steps before its first fall: touchdowns; step length (base travel
    between touchdowns [m]) and step duration [s] as mean and std; largest stance slip [m];
    torque-saturation fraction of LL ticks; non-foot-contact ticks; variance of v_avg_x about its
    command where the command has been constant for settle_steps [m^2/s^2].
    Touchdown instants come from info/phase: (k + 1) dt - phase_k T at the first HL step k of a
    step. Needs TaskSpaceEnv info keys (SpatialEnv's: max_slip_m is then nan)."""
    term = logs["terminated"][..., 0].astype(bool)
    alive = alive_mask(term)
    steps, phase = logs["info/step_count"][..., 0], logs["info/phase"][..., 0]
    base_x = logs["info/base_pos"][..., 0]
    v_cmd = commanded_speed(logs)
    settled = settled_mask(v_cmd, settle_steps) & alive
    e = logs["info/v_avg"][..., 0] - v_cmd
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
    out = np.array(x, dtype=float)
    out[~alive_mask(terminated)] = np.nan
    return out


def speed_response(v_cmd, v, dt: float, max_lag_s: float = 4.0, rate_window_s: float = 0.3) -> dict:
    """How fast the walked speed follows a changing command, per world: the delay that best aligns
    them and how fast the speed changes.

    v_cmd (T,) commanded speed, v (T, N) walked speed (e.g. v_avg, NaN after a fall), dt [s] per
    row. lag_s: the shift k dt in [0, max_lag_s] maximizing the correlation of v_cmd[t] with
    v[t + k] (over the rows where v is finite), corr: that correlation (NaN if a world has under
    2 s of finite rows). rate_up / rate_down [m/s per s]: the largest rise and fall of v over
    `rate_window_s`. A policy that tracks has a lag near its velocity window's half and rates up to
    the command's own."""
    v_cmd, v = np.asarray(v_cmd, float), np.asarray(v, float)
    if v.ndim != 2 or len(v_cmd) != len(v):
        raise ValueError(f"v_cmd must be (T,) and v (T, N) with the same T; got {v_cmd.shape} and {v.shape}")
    T, n = v.shape
    lags = range(0, min(int(round(max_lag_s / dt)), T - 2) + 1)
    w = max(1, int(round(rate_window_s / dt)))
    out = {"lag_s": np.full(n, np.nan), "corr": np.full(n, np.nan), "rate_up": np.full(n, np.nan),
           "rate_down": np.full(n, np.nan)}
    for i in range(n):
        best = (-np.inf, np.nan)
        for k in lags:
            a, b = v_cmd[:T - k], v[k:, i]
            ok = np.isfinite(b)
            if ok.sum() * dt < 2.0 or np.std(a[ok]) == 0 or np.std(b[ok]) == 0:
                continue
            c = float(np.corrcoef(a[ok], b[ok])[0, 1])
            if c > best[0]:
                best = (c, k * dt)
        if np.isfinite(best[0]):
            out["corr"][i], out["lag_s"][i] = best
        d = (v[w:, i] - v[:-w, i]) / (w * dt)
        if np.isfinite(d).any():
            out["rate_up"][i], out["rate_down"][i] = float(np.nanmax(d)), float(-np.nanmin(d))
    return out
