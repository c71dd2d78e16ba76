"""Domain randomization of the planar task-space env (off by default: the paper's figures use the
nominal models).

With `RandomizationConfig(enabled=True)` every world simulates its own copy of the robot's
MjModel, redrawn at each of its resets (from the env's seeded generator, after the episode's
slope and command):

- link masses: each body's mass and inertia x U(mass_scale) (inertia scaled with the mass);
- link CoMs: each body's CoM + U(-com_offset, com_offset) per axis [m];
- joint damping: each dof's damping x U(damping_scale);
- ground friction: the floor's and feet's sliding friction x U(friction_scale), one draw per episode;
- motor torque scale: each actuator delivers U(torque_scale) x the commanded torque (its gear);
- actuation delay: torques reach the motors U{delay_ticks} LL ticks late (Python low levels:
  the fast C path has no torque queue and rejects a non-zero delay);
- observation noise: Gaussian noise of obs_noise_std (one std per observation entry, or one for
  all) on the policy's observation.

What the low level knows: FL and ID-QP read M, bias and passive forces from the world's MjData,
so they see the randomized masses and damping (a model-exact LL); torque scale, delay, friction
and observation noise are unknown to every controller. Each episode's draws are logged as
info/dr_mass_scale (total mass / nominal), info/dr_friction and info/dr_torque_scale (mean).
"""

from dataclasses import dataclass

import mujoco
import numpy as np


@dataclass(frozen=True)
class RandomizationConfig:
    """Ranges of the randomized quantities (used only when enabled)."""

    enabled: bool = False
    mass_scale: tuple[float, float] = (0.85, 1.15)
    com_offset: float = 0.01  # m
    damping_scale: tuple[float, float] = (0.5, 1.5)
    friction_scale: tuple[float, float] = (0.6, 1.2)
    torque_scale: tuple[float, float] = (0.9, 1.1)
    delay_ticks: tuple[int, int] = (0, 0)  # LL ticks (1 ms)
    obs_noise_std: tuple[float, ...] = ()  # () none, one std for all entries, or one per entry

    def __post_init__(self):
        for name in ("mass_scale", "damping_scale", "friction_scale", "torque_scale"):
            lo, hi = getattr(self, name)
            if not 0 < lo <= hi:
                raise ValueError(f"RandomizationConfig.{name} must be (low, high) with 0 < low <= high, got "
                                 f"{getattr(self, name)}")
        if self.com_offset < 0:
            raise ValueError(f"RandomizationConfig.com_offset must be >= 0 m, got {self.com_offset}")
        lo, hi = self.delay_ticks
        if not 0 <= lo <= hi:
            raise ValueError(f"RandomizationConfig.delay_ticks must be (low, high) with 0 <= low <= high, got "
                             f"{self.delay_ticks}")
        if any(s < 0 for s in self.obs_noise_std):
            raise ValueError(f"RandomizationConfig.obs_noise_std must be >= 0, got {self.obs_noise_std}")


class Randomizer:
    """Draws and applies one episode's dynamics to a world's own model copy."""

    def __init__(self, cfg: RandomizationConfig, nominal: mujoco.MjModel, friction_geoms, obs_dim: int):
        self.cfg, self.nominal = cfg, nominal
        self.friction_geoms = np.asarray(friction_geoms)
        std = np.asarray(cfg.obs_noise_std, float)
        if std.size not in (0, 1, obs_dim):
            raise ValueError(f"obs_noise_std needs 0, 1 or {obs_dim} entries, got {cfg.obs_noise_std}")
        self.obs_std = np.broadcast_to(std, (obs_dim,)).copy() if std.size else np.zeros(obs_dim)
        self.robot_bodies = np.array([b for b in range(1, nominal.nbody) if nominal.body_mocapid[b] < 0])  # no ground
        self.nominal_mass = float(nominal.body_mass[self.robot_bodies].sum())

    def model_copy(self) -> mujoco.MjModel:
        import copy  # noqa: PLC0415

        return copy.deepcopy(self.nominal)

    def apply(self, m: mujoco.MjModel, d: mujoco.MjData, rng: np.random.Generator) -> dict:
        """Redraw m's dynamics from the nominal model; returns the episode's draws (see module)."""
        cfg, nom, b = self.cfg, self.nominal, self.robot_bodies
        s = rng.uniform(*cfg.mass_scale, size=len(b))
        m.body_mass[b] = nom.body_mass[b] * s
        m.body_inertia[b] = nom.body_inertia[b] * s[:, None]
        m.body_ipos[b] = nom.body_ipos[b] + rng.uniform(-cfg.com_offset, cfg.com_offset, size=(len(b), 3))
        m.dof_damping[:] = nom.dof_damping * rng.uniform(*cfg.damping_scale, size=nom.nv)
        f = rng.uniform(*cfg.friction_scale)
        m.geom_friction[self.friction_geoms, 0] = nom.geom_friction[self.friction_geoms, 0] * f
        k = rng.uniform(*cfg.torque_scale, size=nom.nu)
        m.actuator_gear[:, 0] = nom.actuator_gear[:, 0] * k
        delay = int(rng.integers(cfg.delay_ticks[0], cfg.delay_ticks[1] + 1))
        mujoco.mj_setConst(m, d)  # subtree masses and the other mass-derived constants
        return {"mass_scale": float(m.body_mass[b].sum()) / self.nominal_mass, "friction": f,
                "torque_scale": float(k.mean()), "delay": delay}

    def noise(self, rng: np.random.Generator, shape) -> np.ndarray:
        return rng.standard_normal(shape) * self.obs_std if self.obs_std.any() else np.zeros(shape)
