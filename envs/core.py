"""The numpy core every world env shares (no torch, no TorchRL): N MuJoCo worlds of one robot,
speed commands, the average-velocity window, simulator-failure checks and config validation.
envs/base.py's WorldsEnv puts TorchRL's EnvBase (specs, TensorDicts) on top; a deployment loop can
drive a core alone (recipes/run_exported.py)."""

import mujoco
import numpy as np

from envs.randomization import Randomizer
from envs.robots import get_robot, load_model
from envs.world import World, task_model
from tsl_rl.control.interface import check_low_level
from tsl_rl.observation import alip_observation, average_velocity

SIM_WARNINGS = tuple(int(getattr(mujoco.mjtWarning, w)) for w in (
    "mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADQACC", "mjWARN_CONTACTFULL", "mjWARN_CNSTRFULL"))


def max_slope_deg(robot: str) -> float:
    """|slope| [deg] the envs of registered robot `robot` are accepted on: its constants'
    max_slope_deg, measured per robot (envs/robots/<robot>/constants.py; the joint-PD envs, which
    reset and step to 85 deg, take their robot's)."""
    return float(get_robot(robot).max_slope_deg)


def validate_common(cfg, reward_terms: tuple[str, ...] = ()) -> None:
    """Checks of the fields every world env config has beyond its parts (each part of
    envs/config.py checks its own fields), and one reward weight per term of `reward_terms` (the
    env's REWARD_TERMS); ValueError names the field and value."""
    if reward_terms and len(cfg.reward.reward_weights) != len(reward_terms):
        raise ValueError(f"reward_weights needs {len(reward_terms)} entries {reward_terms}, got "
                         f"{tuple(cfg.reward.reward_weights)}")
    if cfg.num_worlds < 1:
        raise ValueError(f"num_worlds must be >= 1, got {cfg.num_worlds}")
    slopes = cfg.terrain.slope_range_deg
    limit = max_slope_deg(cfg.robot)
    if max(abs(float(x)) for x in slopes) > limit:
        raise ValueError(f"slope_range_deg {tuple(slopes)} is outside [-{limit:g}, {limit:g}] deg, the "
                         f"slopes robot {cfg.robot!r} resets and steps on (its constants' max_slope_deg)")
    if cfg.extra:
        raise ValueError(f"unknown {type(cfg).__name__} extra keys {sorted(cfg.extra)}")


class WorldsCore:
    """Numpy state of cfg.num_worlds worlds. Subclasses set REWARD_TERMS and INFO_KEYS and fill
    self.obs, self.terms, self.info, self.terminated. Speed commands: `_new_episode(i)` at reset,
    `_advance_commands()` after a step."""

    REWARD_TERMS: tuple[str, ...] = ()
    INFO_KEYS: dict[str, int] = {}

    def _init_core(self, cfg, obs_dim: int, action_low, action_high, window_s: float, model=None):
        """model: the robot's compiled MjModel if the subclass already built it (else compiled here)."""
        self.cfg = cfg
        n = cfg.num_worlds
        self.model, self.robot, self.task, self.worlds = self._build_worlds(cfg, model)
        for k, w in enumerate(self.worlds):
            w.index = k
        if cfg.terrain.ground_friction > 0:
            w0 = self.worlds[0]
            self.model.geom_friction[[w0.floor_geom, *w0.foot_geom], 0] = cfg.terrain.ground_friction
        self.dt_hl = cfg.episode.ticks_per_step * float(self.model.opt.timestep)
        self.window = max(1, round(window_s / self.dt_hl))  # HL steps of the v_avg window
        self.low = np.asarray(action_low, dtype=float)
        self.high = np.asarray(action_high, dtype=float)
        self.weights = np.asarray(cfg.reward.reward_weights, dtype=float)
        self._rng = np.random.default_rng(0)
        self.v_des = np.zeros((n, 2))
        # command ramps in progress: start and target (v_x, v_y), steps done and in all (0: none)
        self._ramp_from, self._ramp_to = np.zeros((n, 2)), np.zeros((n, 2))
        self._ramp_k, self._ramp_len = np.zeros(n, dtype=int), np.zeros(n, dtype=int)
        self.alpha = np.zeros(n)
        self.hist = np.zeros((n, self.window + 1, 3))  # ring buffer of base positions
        self.hist_count = np.zeros(n, dtype=int)
        self.episode_step = np.zeros(n, dtype=int)
        self.obs = np.zeros((n, obs_dim))
        self.terms = np.zeros((n, len(self.REWARD_TERMS)))
        self.info = {k: np.zeros((n, d)) for k, d in self.INFO_KEYS.items()}
        self.terminated = np.zeros(n, dtype=bool)
        self.sim_failed = np.zeros(n, dtype=bool)
        self.sim_failures = 0  # over the env's life

    def _build_worlds(self, cfg, model):
        """(model, robot constants, task model, worlds) of a planar robot; the 3D env overrides."""
        if model is None:
            model = load_model(cfg.robot, cfg.variant)[0]
        robot = get_robot(cfg.robot)
        if cfg.episode.physics_dt > 0:  # e.g. 0.0005 with ticks_per_step=60 keeps the 33.3 Hz HL rate
            model.opt.timestep = cfg.episode.physics_dt
        task = task_model(model, robot)
        return model, robot, task, [World(model, robot, task) for _ in range(cfg.num_worlds)]

    def _set_seed(self, seed: int | None) -> None:
        self._rng = np.random.default_rng(seed)

    # ------------------------------------------------------------------ numpy API (no TorchRL)
    # Subclasses define _reset_world(i) and _step_core(clipped action, entries clipped per world).
    def seed_np(self, seed: int | None) -> None:
        self._set_seed(seed)

    def reset_np(self, mask=None) -> np.ndarray:
        """Reset the worlds in `mask` (all by default); returns the observation (N, obs dim)."""
        idx = np.arange(self.cfg.num_worlds) if mask is None else np.flatnonzero(mask)
        self._reset_worlds(idx)
        return self.obs.copy()

    def _reset_worlds(self, idx) -> None:
        for i in idx:
            self._reset_world(i)

    def step_np(self, action):
        """One HL step from an (N, action dim) action; returns (observation, reward, terminated,
        truncated, info) as numpy arrays, the same values the TorchRL env puts in its TensorDict."""
        self._advance(*self._clip_action(action))
        terminated, truncated = self._done_arrays()
        return (self.obs.copy(), self.terms @ self.weights, terminated, truncated,
                {k: v.copy() for k, v in self.info.items()})

    def _clip_action(self, action: np.ndarray, key: str = "action") -> tuple[np.ndarray, np.ndarray]:
        """(clipped action, entries clipped per world); NaN or inf raises naming the worlds."""
        action = np.asarray(action, dtype=float)
        want = (self.cfg.num_worlds, len(self.low))
        if action.shape != want:
            raise ValueError(f"{type(self).__name__}: key {key!r} has shape {action.shape}; expected {want} "
                             f"(num_worlds, action dim)")
        if not np.all(np.isfinite(action)):
            bad = np.flatnonzero(~np.all(np.isfinite(action), axis=-1)).tolist()
            raise ValueError(f"{type(self).__name__}: key {key!r} holds NaN or inf in worlds {bad}")
        clipped = np.clip(action, self.low, self.high)
        return clipped, np.sum(np.abs(clipped - action) > 1e-7, axis=-1)

    def _advance(self, clipped, n_clipped) -> None:
        """One HL step of every world from a clipped action (step_np and the TorchRL wrapper's
        _step both run this): the step's training pushes, then the core's step."""
        self._draw_pushes()
        self._step_core(clipped, n_clipped)

    # ------------------------------------------------------------------ training pushes
    def _draw_pushes(self) -> None:
        """Start the random training pushes of this HL step (cfg.pushes; nothing drawn when off):
        each world that no push is acting on starts one with probability push_prob."""
        p = self.cfg.pushes
        if p.push_prob <= 0:
            return
        start = self._rng.random(self.cfg.num_worlds) < p.push_prob
        for i in np.flatnonzero(start):
            w = self.worlds[i]
            if w.d.time < w.push_window[1]:  # a push still acting
                continue
            fx = self._rng.uniform(*p.push_force_range)
            lo_y, hi_y = p.push_force_y_range
            fy = self._rng.uniform(lo_y, hi_y) if hi_y > lo_y else lo_y
            w.set_push(np.array([fx, fy, 0.0]), w.d.time, self._rng.uniform(*p.push_duration_s))

    # ------------------------------------------------------------------ speed commands
    def _sample_speed(self):
        """(v_x, v_y) [m/s]: v_x uniform in speed_range; v_y uniform in the config's
        speed_range_y where it has one wider than a point (3D), else 0 (and no draw)."""
        lo, hi = self.cfg.commands.speed_range
        vx = self._rng.uniform(lo, hi)
        lo_y, hi_y = getattr(self.cfg, "speed_range_y", (0.0, 0.0))
        return (vx, self._rng.uniform(lo_y, hi_y) if hi_y > lo_y else lo_y)

    def _profile_speed(self, t):
        """(v_x, v_y) of speed_profile at t [s]: entries (t, v_x) or (t, v_x, v_y), piecewise constant."""
        v = self.cfg.commands.speed_profile[0][1:]
        for entry in self.cfg.commands.speed_profile:
            if t >= entry[0] - 1e-9:
                v = entry[1:]
        return (float(v[0]), float(v[1]) if len(v) > 1 else 0.0)

    def _new_episode(self, i) -> float:
        """Slope and speed command of world i's new episode (drawn in this order); returns v_x."""
        terrain = self.cfg.terrain
        self.alpha[i] = np.deg2rad(self._rng.uniform(*terrain.slope_range_deg))
        if terrain.slope_flat_prob > 0 and self._rng.random() < terrain.slope_flat_prob:
            self.alpha[i] = 0.0
        self.v_des[i] = self._profile_speed(0.0) if self.cfg.commands.speed_profile else self._sample_speed()
        self.hist_count[i] = 0
        self.episode_step[i] = 0
        self._ramp_len[i] = 0
        for arr in self.info.values():
            arr[i] = 0.0
        self.terminated[i] = False
        self.sim_failed[i] = False
        return float(self.v_des[i, 0])

    def _advance_commands(self):
        cfg, n = self.cfg, self.cfg.num_worlds
        self.episode_step += 1
        if cfg.commands.speed_profile:  # speed command schedule
            for i in range(n):
                self.v_des[i] = self._profile_speed(self.episode_step[i] * self.dt_hl)
        elif cfg.commands.speed_resample_prob > 0:
            change = self._rng.random(n) < cfg.commands.speed_resample_prob
            for i in np.flatnonzero(change):
                target = self._sample_speed()
                # draws only when ramps are on: runs without them keep their random sequence
                if cfg.commands.speed_ramp_prob > 0 and self._rng.random() < cfg.commands.speed_ramp_prob:
                    steps = max(1, int(round(self._rng.uniform(*cfg.commands.speed_ramp_s) / self.dt_hl)))
                    self._ramp_from[i], self._ramp_to[i] = self.v_des[i], target
                    self._ramp_k[i], self._ramp_len[i] = 0, steps
                else:
                    self.v_des[i], self._ramp_len[i] = target, 0
            for i in np.flatnonzero(self._ramp_len):  # linear ramps toward their targets
                self._ramp_k[i] += 1
                frac = self._ramp_k[i] / self._ramp_len[i]
                self.v_des[i] = self._ramp_from[i] + min(frac, 1.0) * (self._ramp_to[i] - self._ramp_from[i])
                if frac >= 1.0:
                    self._ramp_len[i] = 0

    def _average_velocity(self, idx, base) -> np.ndarray:
        """(len(idx), 2) average base velocity over the last `window` HL steps (fewer right after
        reset), along the slope and lateral [m/s]; pushes `base` (len(idx), 3) into the buffer."""
        k, slots = self.hist_count[idx], self.window + 1
        self.hist[idx, k % slots] = base
        n_back = np.minimum(k, self.window)
        p_past = self.hist[idx, (k - n_back) % slots]
        self.hist_count[idx] = k + 1
        vx, vy = average_velocity(base, p_past, n_back * self.dt_hl, self.alpha[idx])
        return np.stack([vx, vy], axis=-1)

    def _delayed(self, i: int, u: np.ndarray) -> np.ndarray:
        """The torque reaching world i's motors: u of self.delay[i] ticks ago (zero until then; the
        randomized actuation delay, with self.torque_queue[i] the torques in flight)."""
        if not self.delay[i]:
            return u
        q = self.torque_queue[i]
        q.append(u)
        return q.pop(0) if len(q) > self.delay[i] else np.zeros_like(u)

    # ------------------------------------------------------------------ simulator failures
    def _run_checked(self, i, hl_step, *args) -> None:
        """hl_step(i, *args) on world i, then flag it if the simulator failed (non-finite state or
        a MuJoCo warning; the counters are zeroed first: MuJoCo's own reset zeroes them too)."""
        d = self.worlds[i].d
        for w in SIM_WARNINGS:
            d.warning[w].number = 0
        hl_step(i, *args)
        failed = (any(d.warning[w].number for w in SIM_WARNINGS)
                  or not (np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all() and np.isfinite(d.qacc).all()))
        self.sim_failed[i] = failed
        self.info["sim_failure"][i] = float(failed)

    def _neutralize_failed(self, keep=("sim_failure", "episode_step")) -> None:
        """Finite, neutral outputs for worlds whose simulator failed (they end as truncated)."""
        bad = self.sim_failed
        self.sim_failures += int(bad.sum())
        if bad.any():
            self.obs[bad] = 0.0
            self.terms[bad] = 0.0
            self.terminated[bad] = False
            for k in self.info:
                if k not in keep:
                    self.info[k][bad] = np.nan_to_num(self.info[k][bad], nan=0.0, posinf=0.0, neginf=0.0)

    def _done_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(terminated, truncated) per world: a fall ends as terminated; the episode length or a
        simulator failure as truncated (never both)."""
        truncated = (self.episode_step >= self.cfg.episode.episode_steps) | self.sim_failed
        terminated = self.terminated & ~self.sim_failed
        return terminated, truncated & ~terminated


class TaskSpaceCoreBase(WorldsCore):
    """The HL step every task-space core shares (the planar TaskSpaceCore and the 3D SpatialCore):
    the world loop with its simulator-failure checks, the Python per-tick loop (touchdown check,
    gait references, low-level controller, actuation delay, physics), domain randomization at
    reset, and the observation / reward tail. A robot's core supplies the hooks:

    - `_begin_hl_step(i, action)` -> the action its tick loop runs (command the gait);
    - `_compiled_step(i)` -> True where a compiled loop runs the whole HL step, then
      `_hl_step_compiled(i, action)`;
    - `_check_touchdown(i)` and `_tick_references(i)` -> the tick's task-space references for the
      gait's stance leg (tsl_rl/control/interface.py: PlanarReferences or TSIDTargets);
    - `_observe(idx)`, ending in `_observe_task_space(...)`.

    `self.controller` is the per-tick low level, one interface for every robot and formulation
    (tsl_rl/control/interface.py): `control(world, stance, references) -> (torques, saturated)`,
    `last_fallback` and `reset(world)`, which every world's reset calls."""

    REWARD_TERMS = ("r_vx", "r_vy", "r_Lcom", "r_a")

    @property
    def controller(self):
        """The per-tick low level (tsl_rl/control/interface.py); a wrapper set here (a recorder, a
        timer) must define `control` itself, else TypeError."""
        return self._controller

    @controller.setter
    def controller(self, controller) -> None:
        self._controller = check_low_level(controller, self.cfg.low_level)

    def _init_randomization(self, obs_dim: int) -> None:
        """Randomizer (every world then simulates its own model copy, envs/randomization.py) and the
        per-world actuation delay and torque queue."""
        n, w0 = self.cfg.num_worlds, self.worlds[0]
        self.randomizer = None
        if self.cfg.randomization.enabled:
            self.randomizer = Randomizer(self.cfg.randomization, self.model, [w0.floor_geom, *w0.foot_geom], obs_dim)
            for w in self.worlds:
                w.m = self.randomizer.model_copy()
        self.delay = np.zeros(n, dtype=int)  # actuation delay [ticks] of each world's episode
        self.torque_queue = [[] for _ in range(n)]

    def _randomize_world(self, i: int) -> dict:
        """Draw world i's episode dynamics (nominal when randomization is off); returns the draw."""
        w = self.worlds[i]
        dr = {"mass_scale": 1.0, "friction": 1.0, "torque_scale": 1.0, "delay": 0}
        if self.randomizer is not None:
            dr = self.randomizer.apply(w.m, w.d, self._rng)
        for key in ("mass_scale", "friction", "torque_scale"):
            self.info[f"dr_{key}"][i] = dr[key]
        self.delay[i], self.torque_queue[i] = dr["delay"], []
        return dr

    # ------------------------------------------------------------------ step
    def _reset_worlds(self, idx) -> None:
        for i in idx:  # solver state must not carry over resets (exact resume)
            self.controller.reset(int(i))
        for i in idx:
            self._reset_world(i)

    def _step_core(self, clipped, n_clipped):
        for i in range(self.cfg.num_worlds):
            self._run_checked(i, self._hl_step, clipped[i])
        self.info["clipped"][:, 0] = n_clipped
        self.info["ll_fallback_episode"] += self.info["ll_fallback"]
        with np.errstate(invalid="ignore", over="ignore"):
            self._advance_commands()
            self._observe(np.arange(self.cfg.num_worlds))
            self.terms[:, 3] = np.exp(-np.sum((clipped - self.prev_action) ** 2, axis=-1))
            self.prev_action[:] = clipped
        self._neutralize_failed(keep=("sim_failure", "episode_step", "ll_fallback", "ll_fallback_episode"))

    def _hl_step(self, i, action):
        """One HL step of world i: the compiled loop where it applies, else the Python tick loop."""
        action = self._begin_hl_step(i, action)
        if self._compiled_step(i):
            self._hl_step_compiled(i, action)
        else:
            self._tick_loop(i)

    def _tick_loop(self, i):
        """The HL step's ticks in Python (the compiled loops run the same sequence)."""
        w, ctrl, g = self.worlds[i], self.controller, self.gaits[i]
        saturated = non_foot = fallback = 0
        for _ in range(self.cfg.episode.ticks_per_step):
            self._check_touchdown(i)
            refs = self._tick_references(i)
            u, sat = ctrl.control(w, g.stance, refs)
            saturated += sat
            fallback += ctrl.last_fallback
            w.step(self._delayed(i, u))
            non_foot += w.non_foot_contact()
        self._count_low_level(i, saturated, non_foot, fallback)

    def _count_low_level(self, i, saturated, non_foot, fallbacks) -> None:
        self.info["saturated"][i] = saturated
        self.info["non_foot_contact"][i] = non_foot
        self.info["ll_fallback"][i] = fallbacks

    # ------------------------------------------------------------------ observation
    def _observe_task_space(self, idx, rel_xy, L_xy, base, L_com, mirror=None) -> None:
        """The ALIP observation, reward terms r_vx, r_vy, r_Lcom and the shared info of worlds idx
        from the readout: rel_xy and L_xy (len(idx), 2) in the observation's frame, base positions
        (len(idx), 3), L_com (len(idx), 3); `mirror` (len(idx), 2) maps world velocities into the
        observation's frame (None: the same frame)."""
        v_avg = self._average_velocity(idx, base)
        v_des = self.v_des[idx]
        v_obs, v_des_obs = (v_avg, v_des) if mirror is None else (v_avg * mirror, v_des * mirror)
        self.obs[idx] = alip_observation(rel_xy, L_xy, v_obs, v_des_obs, self.alpha[idx])
        if self.randomizer is not None:
            self.obs[idx] += self.randomizer.noise(self._rng, self.obs[idx].shape)
        err = (v_avg - v_des) / self.cfg.reward.speed_reward_scale
        self.terms[idx, 0] = np.exp(-err[:, 0] ** 2)
        self.terms[idx, 1] = np.exp(-err[:, 1] ** 2)
        self.terms[idx, 2] = np.exp(-np.sum(L_com**2, axis=-1))
        self.info["v_avg"][idx] = v_avg
        self.info["v_des"][idx] = v_des
        self.info["base_pos"][idx] = base
        self.info["episode_step"][idx, 0] = self.episode_step[idx]
