"""Reference gaits for the end-to-end baseline: one gait cycle of a robot walking under the
project's own ALIP planner + FL low level, recorded at 1 kHz by `recipes/make_reference_gait.py`
and stored as text in `envs/robots/<robot>/reference_gait.csv` (regenerated bit-identically).
A robot can also have one cycle per commanded forward speed,
`envs/robots/<robot>/reference_gaits/v<speed>.csv`; a `ReferenceSet` blends them linearly in the
command (the end-to-end configs' `reference_speeds`).

A cycle starts at a touchdown onto the left leg and ends at the next one (two steps). The file
holds `samples` rows uniformly spaced in phase [0, 1): phase, qpos (base x made relative to the
cycle start), qvel. Header comment lines carry robot, commanded and measured speed and the cycle
duration.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

_ROBOTS = Path(__file__).parent / "robots"


def reference_path(robot: str, speed: float | None = None) -> Path:
    """The stored reference of `robot`: its single cycle, or (speed given) its cycle at that
    commanded forward speed [m/s]."""
    if speed is None:
        return _ROBOTS / robot / "reference_gait.csv"
    return _ROBOTS / robot / "reference_gaits" / f"v{speed:+.2f}.csv"


@dataclass(frozen=True)
class ReferenceGait:
    """One periodic gait cycle. qpos (K, nq) and qvel (K, nv) at phases k / K."""

    robot: str
    speed_command: float  # m/s, the ALIP planner's command
    speed: float  # m/s, measured over the cycle
    cycle_duration: float  # s, two steps
    qpos: np.ndarray
    qvel: np.ndarray

    def at(self, phase):
        """(qpos, qvel) at phase in [0, 1) (array (N,) or scalar), linear in phase, periodic; base
        x advances by speed x cycle_duration per cycle so it stays continuous across the wrap."""
        phase = np.asarray(phase, dtype=float) % 1.0
        k = self.qpos.shape[0]
        s = phase * k
        i0 = np.floor(s).astype(int) % k
        i1 = (i0 + 1) % k
        f = (s - np.floor(s))[..., None]
        q1 = self.qpos[i1].copy()
        q1[..., 0] += np.where(i1 == 0, self.speed * self.cycle_duration, 0.0)
        return (1 - f) * self.qpos[i0] + f * q1, (1 - f) * self.qvel[i0] + f * self.qvel[i1]


def write_reference(robot: str, speed_command: float, speed: float, cycle_duration: float,
                    qpos: np.ndarray, qvel: np.ndarray, qpos_names, qvel_names) -> str:
    """The CSV text of a reference (fixed formatting, so a rerun is bit-identical)."""
    k = qpos.shape[0]
    lines = [f"# robot={robot}", f"# speed_command={speed_command:.6f}", f"# speed={speed:.9e}",
             f"# cycle_duration={cycle_duration:.9e}", f"# samples={k}",
             ",".join(["phase", *(f"qpos_{n}" for n in qpos_names), *(f"qvel_{n}" for n in qvel_names)])]
    for i in range(k):
        row = [i / k, *qpos[i], *qvel[i]]
        lines.append(",".join(f"{v:.9e}" for v in row))
    return "\n".join(lines) + "\n"


def load_reference(robot: str, path=None) -> ReferenceGait:
    """Read `robot`'s stored reference (or the file at `path`); a missing file names the script
    that makes it."""
    path = Path(path) if path is not None else reference_path(robot)
    if not path.exists():
        raise FileNotFoundError(f"no reference gait at {path}; make it with "
                                f"`python recipes/make_reference_gait.py --robot {robot}`")
    meta, header, rows = {}, None, []
    for line in path.read_text().splitlines():
        if line.startswith("#"):
            key, value = line[1:].strip().split("=", 1)
            meta[key] = value
        elif header is None:
            header = line.split(",")
        else:
            rows.append([float(v) for v in line.split(",")])
    data = np.asarray(rows)
    nq = sum(h.startswith("qpos_") for h in header)
    if meta.get("robot") != robot:
        raise ValueError(f"{path} holds robot {meta.get('robot')!r}, expected {robot!r}")
    return ReferenceGait(robot=robot, speed_command=float(meta["speed_command"]), speed=float(meta["speed"]),
                         cycle_duration=float(meta["cycle_duration"]), qpos=data[:, 1:1 + nq], qvel=data[:, 1 + nq:])


@dataclass(frozen=True)
class ReferenceSet:
    """Reference cycles recorded at several commanded forward speeds, keyed and blended by the
    speed each cycle walks (its measured `speed`: the ALIP planner's cycles walk slower than their
    command at low speeds, e.g. 0.16 m/s at 0.25), linearly in the env's command v (clamped to
    that range). At a command between two speeds, the pose at a phase is the weighted mean of
    both cycles' poses at that phase, and so is the cycle duration. One cycle is the single
    reference of old, returned unchanged (bit-identical)."""

    gaits: tuple[ReferenceGait, ...]

    def __post_init__(self):
        if not self.gaits:
            raise ValueError("a ReferenceSet needs at least one reference gait")
        speeds = [g.speed for g in self.gaits]
        if any(b <= a for a, b in zip(speeds, speeds[1:], strict=False)):
            raise ValueError(f"reference gaits must walk strictly increasing speeds in the order given, got {speeds}")
        shapes = {(g.qpos.shape, g.qvel.shape) for g in self.gaits}
        if len(shapes) > 1:
            raise ValueError(f"reference gaits need the same samples and coordinates, got shapes {sorted(shapes)}")

    @property
    def speeds(self) -> np.ndarray:
        """The speed [m/s] each cycle walks (the blend's abscissa)."""
        return np.array([g.speed for g in self.gaits])

    @property
    def qpos(self) -> np.ndarray:
        """Every cycle's qpos rows stacked (the action bounds' mean pose)."""
        return np.concatenate([g.qpos for g in self.gaits])

    def _weights(self, v) -> np.ndarray:
        """(N, K) hat-function weights of the K speeds at commands v (N,)."""
        sp = self.speeds
        v = np.clip(np.asarray(v, dtype=float), sp[0], sp[-1])
        return np.stack([np.interp(v, sp, np.eye(len(sp))[k]) for k in range(len(sp))], axis=-1)

    def cycle_duration(self, v=None):
        """Cycle duration [s] at command v (N,), or the one cycle's."""
        if len(self.gaits) == 1:
            return self.gaits[0].cycle_duration
        return self._weights(v) @ np.array([g.cycle_duration for g in self.gaits])

    def at(self, phase, v=None):
        """(qpos, qvel) at phase (N,) or a scalar, for command v (the same shape); see
        ReferenceGait.at."""
        if len(self.gaits) == 1:
            return self.gaits[0].at(phase)
        if v is None:
            raise ValueError(f"a ReferenceSet of speeds {self.speeds.tolist()} needs the command v")
        w = self._weights(v)
        qs, vs = zip(*(g.at(phase) for g in self.gaits), strict=True)
        return (np.sum([w[..., k, None] * q for k, q in enumerate(qs)], axis=0),
                np.sum([w[..., k, None] * q for k, q in enumerate(vs)], axis=0))


def load_references(robot: str, reference_file: str = "", speeds=()) -> ReferenceSet:
    """The end-to-end env's references: one cycle per commanded speed in `speeds` (files under
    envs/robots/<robot>/reference_gaits/), else the single `reference_file` (or the robot's stored
    reference)."""
    if speeds and reference_file:
        raise ValueError(f"give reference_speeds or reference_file, not both (got {tuple(speeds)} and "
                         f"{reference_file!r})")
    if not speeds:
        return ReferenceSet((load_reference(robot, reference_file or None),))
    gaits = []
    for v in sorted(speeds):
        path = reference_path(robot, v)
        if not path.exists():
            raise FileNotFoundError(f"no reference gait at {v:+.2f} m/s ({path}); make it with "
                                    f"`python recipes/make_reference_gait.py --robot {robot} --speeds {v}`")
        g = load_reference(robot, path)
        if abs(g.speed_command - v) > 1e-6:
            raise ValueError(f"{path} was recorded at {g.speed_command} m/s, expected {v}")
        gaits.append(g)
    return ReferenceSet(tuple(gaits))
