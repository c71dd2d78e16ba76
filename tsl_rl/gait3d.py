"""Gait generator of the 3D robot (Digit): step timing and task-space references for one world.

The planar gait (tsl_rl.gait) in three dimensions, with the centre of mass as the reference point
of the horizontal swing motion (the 3D ALIP state is the CoM's, see envs/spatial_env.py):

- swing x and y (sole centre minus CoM, world axes) are quintics re-planned at each HL command
  from the current reference position, velocity and acceleration to the commanded landing point
  (p_sw_x, p_sw_y) with end velocity -v_CoM, so the foot lands at rest in the world; the first
  plan of a step starts at the lift-off sole's measured relative position and velocity;
  re-planning stops after `freeze_phase`;
- swing z (world) is the planar gait's 5th-order Bezier from the lift-off height to the ground
  under the landing point (slope alpha, uphill toward +x) minus `landing_offset`, `clearance`
  above the start-end line at T/2, descending at `late_descent_speed` after phase 1;
- torso pitch and the base height above the stance contact, H_nom + dh, pass through the
  critically damped filters of the planar gait.
"""

import math

import numpy as np

from tsl_rl.gait import GaitConfig, _Filter2, eval_poly, quintic, swing_z_bezier


class Gait3D:
    """Gait state of one 3D world; `advance` is called once per 1 kHz tick."""

    def __init__(self, cfg: GaitConfig):
        self.cfg = cfg

    def reset(self, stance: int, p_rel, v_rel, z_sw: float, pitch: float, height: float, alpha: float, command):
        """Start a step with leg `stance` (0 left, 1 right) on the ground. p_rel, v_rel: swing sole
        minus CoM (x, y) and its rate; z_sw: swing sole height (world); command: HL action (4,)."""
        self.alpha, self.tan_alpha = float(alpha), math.tan(alpha)
        self.command = [float(c) for c in command]
        self.v_land = np.zeros(2)
        w = self.cfg.filter_omega
        self.f_pitch = _Filter2(pitch, w)
        self.f_dh = _Filter2(height - self.cfg.nominal_height, w)
        self.n_steps, self.n_scuffs = 0, 0
        self._start_step(stance, p_rel, v_rel, z_sw)

    def _start_step(self, stance, p_rel, v_rel, z_sw):
        self.stance, self.t, self._t_plan = stance, 0.0, 0.0
        self.z0 = float(z_sw)
        T = self.cfg.step_duration
        self._c = [quintic(float(p_rel[k]), float(v_rel[k]), 0.0, self.command[k], T, self.v_land[k])
                   for k in range(2)]

    @property
    def swing(self) -> int:
        return 1 - self.stance

    @property
    def phase(self) -> float:
        """Time since touchdown over T (exceeds 1 in a late step)."""
        return self.t / self.cfg.step_duration

    def _swing_xy(self):
        s = min(self.t, self.cfg.step_duration) - self._t_plan
        return [eval_poly(c, s) for c in self._c]

    def set_command(self, command, com_velocity) -> None:
        """New HL action (4,) (landing x, y relative to the CoM in world axes [m], pitch [rad],
        dh [m]) and the CoM's horizontal velocity (2,) [m/s]; re-plans before the freeze phase."""
        self.command = [float(c) for c in command]
        self.v_land = -np.asarray(com_velocity, float)[:2]
        if self.phase < self.cfg.freeze_phase:
            now = self._swing_xy()
            self._t_plan = self.t
            rest = self.cfg.step_duration - self.t
            self._c = [quintic(*now[k], self.command[k], rest, self.v_land[k]) for k in range(2)]

    def touchdown(self, p_rel, v_rel, z_sw: float) -> None:
        """Switch stance; p_rel, v_rel, z_sw describe the new swing sole (see reset)."""
        self.n_steps += 1
        self._start_step(1 - self.stance, p_rel, v_rel, z_sw)

    def advance(self, dt: float, com_x: float):
        """References of this tick, then time advances by dt. com_x: CoM world x [m] (for the
        ground height under the landing point).

        Returns (pitch (p, v, a), base height above the contact (h, v, a), swing (pos (3,),
        vel (3,), acc (3,)) with x, y relative to the CoM and z in the world)."""
        cfg, T = self.cfg, self.cfg.step_duration
        pitch = self.f_pitch.step(self.command[2], dt)
        dh = self.f_dh.step(self.command[3], dt)
        sx, sy = self._swing_xy()
        if self.t >= T:
            sx, sy = (sx[0], 0.0, 0.0), (sy[0], 0.0, 0.0)
        zT = (com_x + self.command[0]) * self.tan_alpha - cfg.landing_offset
        tau = self.t / T
        if tau <= 1.0:
            z, d1, d2, _, _ = swing_z_bezier(tau, self.z0, zT, cfg.swing_clearance)
            sz = (z, d1 / T, d2 / (T * T))
        else:
            sz = (zT - cfg.late_descent_speed * (self.t - T), -cfg.late_descent_speed, 0.0)
        h = (cfg.nominal_height + dh[0], dh[1], dh[2])
        self.t += dt
        pos = np.array([sx[0], sy[0], sz[0]])
        vel = np.array([sx[1], sy[1], sz[1]])
        acc = np.array([sx[2], sy[2], sz[2]])
        return pitch, h, (pos, vel, acc)
