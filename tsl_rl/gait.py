"""Gait generator: step timing, stance switching and task-space references for one world.

Task-space outputs (seed paper, "Task-space outputs"), all in the world frame with gravity
along -z, positions relative to the base (hip) site:

    y = (torso pitch [rad], base height above stance contact [m], swing x [m], swing z [m]
         [, swing foot pitch [rad], stance foot pitch [rad]])   # last two for flat feet

HL commands a = (p_sw_x(T), p_sw_y(T), torso pitch, height offset) arrive at 33 Hz and never
make the LL reference jump:
- swing x is a quintic re-planned at each command from the current reference position,
  velocity and acceleration to the new target with zero end velocity and acceleration (C2); the
  first plan of a step starts at the lift-off foot's FK position and velocity (a plain
  minimum-jerk from rest saturated the torques at 1 m/s: walking probe pitfall 6). Re-planning
  stops after `freeze_phase` of the step (short re-plans need huge accelerations). The foot
  arrives with velocity -v_base relative to the base (ground-speed matching, v_base given with
  each command), so it lands nearly at rest in the world: a foot arriving at rest relative to
  the base hit the ground at base speed and slid 1-2 cm per step;
- swing z is a 5th-order Bezier [z0, z0, m, m, zT, zT] with m = (z0 + zT)/2 + 1.6 c so the foot
  is c above the start-end line at T/2, and zT = -(H_nom + dh) + p_x tan(alpha) - p_off;
- torso pitch, height offset and the p_x inside zT pass through a critically damped 2nd-order
  filter (continuous position and velocity).

Step timing: a touchdown is the swing foot touching the ground at phase >= touchdown_min_phase
(earlier contacts are scuffs, counted, and the swing continues). A late swing (phase > 1) holds
x at the target and keeps descending at `late_descent_speed` until contact.
"""

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class GaitConfig:
    """Gait parameters; robot-specific defaults come from the robot's constants."""

    step_duration: float  # s, T
    swing_clearance: float  # m, c
    nominal_height: float  # m, H_nom (base above stance contact)
    landing_offset: float = 0.005  # m, p_z_off of the paper: makes sure the foot reaches ground
    touchdown_min_phase: float = 0.5  # contacts before this phase are not touchdowns
    freeze_phase: float = 0.9  # no swing-x re-plan after this phase
    late_descent_speed: float = 0.25  # m/s, swing z descent after phase 1
    filter_omega: float = 30.0  # rad/s, reference filter bandwidth (~33 ms time constant)
    foot_pitch_outputs: bool = False  # flat feet: track swing and stance foot pitch
    # on a slope (tan alpha), the base height reference is H_nom + dh above the ground under the
    # base, z_contact + tan(alpha) (x_base - x_contact), instead of above the stance contact: the
    # CoM moves parallel to the ground, so the angular momentum about the contact carries over a
    # touchdown as on flat ground (the contacts differ along the slope, parallel to the velocity).
    # Held above the contact, each downhill touchdown adds m dz v_x and starts the base dz too
    # high. The planar gait's swing-z target (p_x tan(alpha) below the base's H_nom + dh) assumes
    # it. Applied per tick by the cores (envs/task_space_core.py, envs/spatial_core.py) and the C / C++
    # HL steps; equal on flat ground
    height_follows_slope: bool = False

    def __post_init__(self):
        for name in ("step_duration", "nominal_height", "filter_omega"):
            if getattr(self, name) <= 0:
                raise ValueError(f"GaitConfig.{name} must be > 0, got {getattr(self, name)}")
        if not 0.0 < self.touchdown_min_phase < 1.0:
            raise ValueError(f"touchdown_min_phase must be in (0, 1), got {self.touchdown_min_phase}")


def quintic(p0, v0, a0, p1, duration, v1=0.0):
    """Coefficients c0..c5 of p(s) = sum c_k s^k, s in [0, duration], from (p0, v0, a0) to
    (p1, v1, 0): the minimum-jerk curve with these boundary conditions."""
    d = duration
    d2, d3, d4, d5 = d * d, d**3, d**4, d**5
    c3 = (20 * (p1 - p0) - (8 * v1 + 12 * v0) * d - (3 * a0) * d2) / (2 * d3)
    c4 = (30 * (p0 - p1) + (14 * v1 + 16 * v0) * d + (3 * a0) * d2) / (2 * d4)
    c5 = (12 * (p1 - p0) - (6 * v1 + 6 * v0) * d - a0 * d2) / (2 * d5)
    return (p0, v0, a0 / 2.0, c3, c4, c5)


def eval_poly(c, s):
    """(p, v, a) of the quintic c at s."""
    p = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))))
    v = c[1] + s * (2 * c[2] + s * (3 * c[3] + s * (4 * c[4] + s * 5 * c[5])))
    a = 2 * c[2] + s * (6 * c[3] + s * (12 * c[4] + s * 20 * c[5]))
    return p, v, a


def swing_z_bezier(tau, z0, zT, clearance):
    """Bezier [z0, z0, m, m, zT, zT]: returns (z, dz/dtau, d2z/dtau2, dz/dzT, d(dz/dtau)/dzT)."""
    m = 0.5 * (z0 + zT) + 1.6 * clearance
    u = 1.0 - tau
    b2 = 10 * tau**2 * u**3
    b3 = 10 * tau**3 * u**2
    b45 = 5 * tau**4 * u + tau**5
    z = z0 * (u**5 + 5 * tau * u**4) + m * (b2 + b3) + zT * b45
    # first derivative: 5 * sum (b_{i+1} - b_i) B_{i,4}; nonzero differences at i = 1, 3
    d1 = 20 * tau * u**3 * (m - z0) + 20 * tau**3 * u * (zT - m)
    # second derivative: 20 * sum (b_{i+2} - 2 b_{i+1} + b_i) B_{i,3}
    s0, s1, s2, s3 = m - z0, z0 - m, zT - m, m - zT  # second differences (i = 0..3)
    d2 = 20 * (s0 * u**3 + 3 * s1 * tau * u**2 + 3 * s2 * tau**2 * u + s3 * tau**3)
    dz_dzT = 0.5 * (b2 + b3) + b45
    dd1_dzT = 10 * tau * u**3 + 10 * tau**3 * u
    return z, d1, d2, dz_dzT, dd1_dzT


class _Filter2:
    """Critically damped 2nd-order filter x'' = w^2 (u - x) - 2 w x', semi-implicit Euler."""

    __slots__ = ("x", "v", "w")

    def __init__(self, x, w):
        self.x, self.v, self.w = x, 0.0, w

    def step(self, u, dt):
        """Advance one tick toward u; returns (x, v, a) before the update."""
        a = self.w * self.w * (u - self.x) - 2.0 * self.w * self.v
        x, v = self.x, self.v
        self.v += dt * a
        self.x += dt * self.v
        return x, v, a


class Gait:
    """Gait state of one world. `advance` is called once per 1 kHz tick."""

    def __init__(self, cfg: GaitConfig):
        self.cfg = cfg

    def reset(self, stance, p_sw, v_sw, pitch, height, alpha, command):
        """Start a step with leg `stance` (0 left, 1 right) on the ground.

        p_sw, v_sw: swing foot (x, z) position [m] and velocity [m/s] relative to the base;
        pitch [rad] and height [m] are the current torso pitch and base height (the filters start
        there); alpha the slope [rad]; command the initial HL action (4,).
        """
        self.alpha, self.tan_alpha = alpha, math.tan(alpha)
        self.command = [float(c) for c in command]
        self.v_land = 0.0
        w = self.cfg.filter_omega
        self.f_pitch = _Filter2(pitch, w)
        self.f_dh = _Filter2(height - self.cfg.nominal_height, w)
        self.f_px = _Filter2(float(p_sw[0]), w)
        self.n_steps, self.n_scuffs = 0, 0
        self._start_step(stance, p_sw, v_sw)

    def _start_step(self, stance, p_sw, v_sw):
        self.stance, self.t = stance, 0.0
        self.z0 = float(p_sw[1])
        self._t_plan = 0.0
        self._cx = quintic(float(p_sw[0]), float(v_sw[0]), 0.0, self.command[0], self.cfg.step_duration,
                           self.v_land)

    @property
    def swing(self):
        """Index of the swing leg."""
        return 1 - self.stance

    @property
    def phase(self):
        """Time since touchdown over T (exceeds 1 in a late step)."""
        return self.t / self.cfg.step_duration

    def set_command(self, command, base_velocity: float = 0.0):
        """New HL action (4,) at 33 Hz and the base's horizontal velocity [m/s]; re-plans swing x
        before the freeze phase."""
        self.command = [float(c) for c in command]
        self.v_land = -float(base_velocity)
        if self.phase < self.cfg.freeze_phase:
            p, v, a = self._swing_x()
            self._t_plan = self.t
            self._cx = quintic(p, v, a, self.command[0], self.cfg.step_duration - self.t, self.v_land)

    def _swing_x(self):
        s = min(self.t, self.cfg.step_duration) - self._t_plan
        return eval_poly(self._cx, s)

    def touchdown(self, p_sw, v_sw):
        """Switch stance: the old swing foot is now the stance foot; p_sw, v_sw are the new
        swing foot's (x, z) position and velocity relative to the base."""
        self.n_steps += 1
        self._start_step(1 - self.stance, p_sw, v_sw)

    def advance(self, dt):
        """References (y_d, y_d_dot, y_d_ddot) at the current tick, then advance time by dt."""
        cfg = self.cfg
        pitch = self.f_pitch.step(self.command[2], dt)
        dh = self.f_dh.step(self.command[3], dt)
        px = self.f_px.step(self.command[0], dt)
        sx = self._swing_x()
        if self.t >= cfg.step_duration:
            sx = (sx[0], 0.0, 0.0)
        zT = -(cfg.nominal_height + dh[0]) + px[0] * self.tan_alpha - cfg.landing_offset
        zT_v = -dh[1] + px[1] * self.tan_alpha
        zT_a = -dh[2] + px[2] * self.tan_alpha
        T = cfg.step_duration
        tau = self.t / T
        if tau <= 1.0:
            z, d1, d2, wz, wd1 = swing_z_bezier(tau, self.z0, zT, cfg.swing_clearance)
            sz = (z, d1 / T + wz * zT_v, d2 / (T * T) + 2.0 * wd1 / T * zT_v + wz * zT_a)
        else:
            sz = (zT - cfg.late_descent_speed * (self.t - T), zT_v - cfg.late_descent_speed, zT_a)
        h = (cfg.nominal_height + dh[0], dh[1], dh[2])
        y = [pitch[0], h[0], sx[0], sz[0]]
        yd = [pitch[1], h[1], sx[1], sz[1]]
        ydd = [pitch[2], h[2], sx[2], sz[2]]
        if cfg.foot_pitch_outputs:  # both feet parallel to the ground (pitch -alpha about +y)
            y += [-self.alpha, -self.alpha]
            yd += [0.0, 0.0]
            ydd += [0.0, 0.0]
        self.t += dt
        return y, yd, ydd
