"""The numpy core of TaskSpaceEnv (no torch, no TorchRL): config, worlds, gaits, low levels and
the HL step. envs/task_space.py's TaskSpaceEnv (whose docstring holds the TensorDict contract)
adds TorchRL's EnvBase; `TaskSpaceCore(cfg)` alone serves deployment loops (recipes/run_exported.py)
through reset_np / step_np with the same numbers.
"""


from dataclasses import dataclass, field

import numpy as np

from envs.config import Commands, Episode, Pushes, Reward, Terrain, replace_checked
from envs.core import TaskSpaceCoreBase, validate_common
from envs.low_level import PLANAR, low_level
from envs.randomization import RandomizationConfig
from envs.robots import get_robot
from envs.world import World
from tsl_rl.control.fast import FastLowLevel
from tsl_rl.control.fl import FLConfig
from tsl_rl.control.idqp import IDQPConfig
from tsl_rl.control.interface import PlanarReferences
from tsl_rl.gait import Gait, GaitConfig
from tsl_rl.observation import OBS_DIM

REWARD_TERMS = TaskSpaceCoreBase.REWARD_TERMS
INFO_KEYS = {"v_avg": 2, "v_des": 2, "base_pos": 3, "com_x": 1, "com_z": 1, "L_com": 1, "phase": 1, "step_count": 1,
             "episode_step": 1, "L_touchdown": 1, "saturated": 1, "clipped": 1, "non_foot_contact": 1, "slip": 1,
             "ll_fallback": 1, "ll_fallback_episode": 1, "sim_failure": 1,
             "dr_mass_scale": 1, "dr_friction": 1, "dr_torque_scale": 1}


@dataclass(frozen=True)
class TaskSpaceConfig:
    """Configuration of TaskSpaceEnv. Build with `TaskSpaceConfig.for_robot(name, **overrides)`
    so robot-specific defaults come from the robot's constants."""

    robot: str
    variant: str
    gait: GaitConfig
    fl: FLConfig
    action_low: tuple[float, ...]
    action_high: tuple[float, ...]
    episode: Episode  # 300 HL steps of 30 ticks; fall limits from the robot's constants
    num_worlds: int = 16
    # envs/low_level.py: "fast" C gait + FL; "reference" Python gait + FL; "idqp" Python gait + ID-QP
    low_level: str = "fast"
    idqp: IDQPConfig = field(default_factory=IDQPConfig)  # used when low_level == "idqp"
    # (r_vx, r_vy, r_Lcom, r_a): the paper's planar weights
    reward: Reward = field(default_factory=lambda: Reward(reward_weights=(0.6, 0.0, 0.2, 0.2)))
    commands: Commands = field(default_factory=Commands)  # v_x in [-1, 1] m/s; profile ((t s, v m/s), ...)
    terrain: Terrain = field(default_factory=Terrain)  # flat
    pushes: Pushes = field(default_factory=Pushes)  # random training pushes: off
    init_height_std: float = 0.01  # m
    init_pitch_std: float = 0.03  # rad
    init_spread_std: float = 0.01  # m
    init_qvel_std: float = 0.02  # rad/s or m/s per joint
    randomization: RandomizationConfig = field(default_factory=RandomizationConfig)  # off: nominal dynamics
    extra: dict = field(default_factory=dict)  # reserved; must stay empty

    @classmethod
    def for_robot(cls, robot: str, **overrides) -> "TaskSpaceConfig":
        """Defaults of `robot` (see envs/robots/<robot>/constants.py) with `overrides`."""
        r = get_robot(robot)
        base = cls(
            robot=robot,
            variant=next(iter(r.variants)),
            gait=GaitConfig(step_duration=r.step_duration, swing_clearance=r.swing_clearance,
                            nominal_height=r.nominal_base_height, foot_pitch_outputs=r.flat_feet),
            fl=FLConfig(kp=r.fl_kp, kd=r.fl_kd),
            action_low=r.action_low,
            action_high=r.action_high,
            episode=Episode(pitch_limit=r.pitch_limit, min_base_height=r.min_base_height),
        )
        return replace_checked(base, **overrides)

    def __post_init__(self):
        validate_common(self, TaskSpaceCoreBase.REWARD_TERMS)
        if len(self.action_low) != 4 or len(self.action_high) != 4:
            raise ValueError("action_low and action_high must have 4 entries")
        compiled = low_level(self.low_level, PLANAR).compiled  # raises for an unknown name
        if self.randomization.enabled and self.randomization.delay_ticks[1] > 0 and compiled:
            raise ValueError("randomization.delay_ticks > 0 needs a Python low level ('reference' or 'idqp'): "
                             "the fast C path has no torque queue")


class TaskSpaceCore(TaskSpaceCoreBase):
    """Batched HL task-space worlds as numpy arrays (TaskSpaceEnv's contract, without TensorDicts)."""

    REWARD_TERMS = REWARD_TERMS
    INFO_KEYS = INFO_KEYS

    def __init__(self, cfg: TaskSpaceConfig):
        """The numpy core alone (no TorchRL): reset_np / step_np. TaskSpaceEnv wraps it for TorchRL."""
        self._init_core(cfg, OBS_DIM, cfg.action_low, cfg.action_high, cfg.gait.step_duration)
        self._init_task_space()

    def _init_task_space(self):
        cfg = self.cfg
        n = cfg.num_worlds
        self.gaits = [Gait(cfg.gait) for _ in range(n)]
        spec = low_level(cfg.low_level, PLANAR)
        self.controller = spec.build(self)  # the per-tick controller (envs/low_level.py)
        self.fast = None
        if spec.compiled:  # the C loop of a whole HL step (gait + FL + physics)
            w0 = self.worlds[0]
            self.fast = FastLowLevel(self.model, self.task, cfg.gait, cfg.fl, w0.floor_geom, w0.foot_geom)
            self.fast_state = [None] * n
        self._init_randomization(OBS_DIM)
        self.prev_action = np.zeros((n, 4))
        self.stance_start = np.zeros((n, 3))  # stance contact point at its touchdown
        self._ro = np.zeros((n, World.READOUT))  # per-world state readout (World.readout layout)

    def alip_parameters(self) -> dict:
        """What an ALIP planner needs to know about this env (tsl_rl.planners.alip_planner_for):
        the planar model, the robot's mass (the torso's subtree), the nominal height as H, the
        gait's step duration and the action bounds."""
        cfg = self.cfg
        return {"dims": 2, "mass": float(self.model.body_subtreemass[self.task.torso_body]),
                "height": cfg.gait.nominal_height, "step_duration": cfg.gait.step_duration,
                "action_low": cfg.action_low, "action_high": cfg.action_high}

    def _reset_world(self, i):
        cfg, rng, w, g = self.cfg, self._rng, self.worlds[i], self.gaits[i]
        v = self._new_episode(i)
        self._randomize_world(i)
        w.set_slope(self.alpha[i])
        w.set_push(np.zeros(3), 0.0, 0.0)
        d = w.d
        d.time = 0.0
        d.qvel[:] = 0.0
        d.qpos[:] = w.stand_pose(
            height=cfg.gait.nominal_height + cfg.init_height_std * rng.standard_normal(),
            pitch=cfg.init_pitch_std * rng.standard_normal(),
            half_spread=self.robot.stance_half_spread + cfg.init_spread_std * rng.standard_normal())
        d.qvel[3:] = cfg.init_qvel_std * rng.standard_normal(self.model.nv - 3)
        w.forward()
        stance = 0 if v >= 0 else 1  # rear leg (left is behind) w.r.t. the command
        p_sw, v_sw = self._rel_foot(i, 1 - stance)
        a0 = np.clip(np.array([p_sw[0], 0.0, 0.0, 0.0]), self.low, self.high)
        g.reset(stance, p_sw, v_sw, w.torso_pitch(), self._height(i, stance), self.alpha[i], a0)
        self.prev_action[i] = a0
        self.stance_start[i] = w.contact_point(stance)
        if self.fast is not None:
            self.fast_state[i] = FastLowLevel.state_from_gait(g, w.normal, self.stance_start[i])
        self._observe(np.array([i]))

    # ------------------------------------------------------------------ helpers
    def _height(self, i, stance):
        w = self.worlds[i]
        return float(w.base_pos()[2] - w.contact_point(stance)[2])

    def _rel_foot(self, i, leg):
        """(x, z) position and velocity of leg's contact point relative to the base."""
        w = self.worlds[i]
        pc, pb = w.contact_point(leg), w.base_pos()
        p = pc - pb
        v = w.point_velocity(pc, self.task.foot_body[leg]) - w.point_velocity(pb, self.task.torso_body)
        return (p[0], p[2]), (v[0], v[2])

    def _begin_hl_step(self, i, action):
        if self.fast is None:  # the Python gait takes the command; the C loop takes it itself
            w = self.worlds[i]
            self.gaits[i].set_command(action, w.point_velocity(w.base_pos(), self.task.torso_body)[0])
        return action

    def _compiled_step(self, i) -> bool:
        return self.fast is not None

    def _hl_step_compiled(self, i, action):
        w, s = self.worlds[i], self.fast_state[i]
        s.push_force[:] = w.push_force.tolist()
        s.push_t0, s.push_t1 = w.push_window
        out = self.fast.hl_step(w.d, s, action, self.cfg.episode.ticks_per_step, model=w.m)
        self._count_low_level(i, out.saturated, out.non_foot, 0)  # the C FL solves no QP: no fallback
        self.info["slip"][i] = s.slip_max
        self.info["L_touchdown"][i] = s.L_td

    def _check_touchdown(self, i):
        w, g = self.worlds[i], self.gaits[i]
        if w.foot_in_contact(g.swing):
            if g.phase >= self.cfg.gait.touchdown_min_phase:
                self._touchdown(i)
            else:
                g.n_scuffs += 1

    def _tick_references(self, i) -> PlanarReferences:
        w, g = self.worlds[i], self.gaits[i]
        y, yd, ydd = g.advance(w.dt)
        if self.cfg.gait.height_follows_slope and g.tan_alpha != 0.0:  # above the ground under the base (GaitConfig)
            pb, pc = w.base_pos(), w.contact_point(g.stance)
            y[1] += g.tan_alpha * (pb[0] - pc[0])
            yd[1] += g.tan_alpha * w.point_velocity(pb, w.task.torso_body)[0]
        return PlanarReferences(y, yd, ydd)

    @property
    def stance(self) -> np.ndarray:
        """Each world's stance leg now (0 left, 1 right) on either low-level path, as SpatialCore's
        `stance` array (read by per-tick recorders such as recipes/make_reference_gait.py)."""
        return np.array([self._gait_status(i)[0] for i in range(self.cfg.num_worlds)], dtype=int)

    def _gait_status(self, i):
        """(stance leg, phase, touchdowns) of world i on either low-level path."""
        if self.fast is not None:
            s = self.fast_state[i]
            return s.stance, s.t / self.cfg.gait.step_duration, s.n_steps
        g = self.gaits[i]
        return g.stance, g.phase, g.n_steps

    def _touchdown(self, i):
        w, g = self.worlds[i], self.gaits[i]
        old_stance = g.stance
        slip = np.linalg.norm((w.contact_point(old_stance) - self.stance_start[i])[[0, 2]])
        self.info["slip"][i] = max(self.info["slip"][i, 0], slip)
        p_sw, v_sw = self._rel_foot(i, old_stance)
        g.touchdown(p_sw, v_sw)
        pc = w.contact_point(g.stance)
        self.stance_start[i] = pc
        self.info["L_touchdown"][i] = w.angular_momentum(pc)[0][1]

    def _observe(self, idx):
        """Observation, reward terms, info and termination of worlds idx (1-d index array)."""
        ro = self._ro
        for i in idx:
            stance, phase, n_steps = self._gait_status(i)
            if self.fast is not None:
                self.fast.readout(self.worlds[i].d, self.fast_state[i], ro[i], model=self.worlds[i].m)
            else:
                self.worlds[i].readout(stance, ro[i])
            self.info["phase"][i] = phase
            self.info["step_count"][i] = n_steps
        r = ro[idx]
        base, pc, L, L_com, com, pitch = r[:, 0:3], r[:, 3:6], r[:, 6], r[:, 7:10], r[:, 10:13], r[:, 13]
        zeros = np.zeros(len(idx))
        self._observe_task_space(idx, np.stack([base[:, 0] - pc[:, 0], zeros], -1), np.stack([zeros, L], -1),
                                 base, L_com)
        info = self.info
        info["com_x"][idx, 0] = com[:, 0] - pc[:, 0]
        info["com_z"][idx, 0] = com[:, 2] - pc[:, 2]
        info["L_com"][idx, 0] = L_com[:, 1]
        height = base[:, 2] - pc[:, 2]
        ep = self.cfg.episode
        self.terminated[idx] = (r[:, 14] < 0.5) | (np.abs(pitch) >= ep.pitch_limit) | (height < ep.min_base_height)
