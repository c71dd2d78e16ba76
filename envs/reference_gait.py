"""Reference gaits for the end-to-end baseline: one gait cycle of a robot walking under the
project's own ALIP planner + FL low level, recorded at 1 kHz by `recipes/make_reference_gait.py`
and stored as text in `envs/robots/<robot>/reference_gait.csv` (regenerated bit-identically).

A cycle starts at a touchdown onto the left leg and ends at the next one (two steps). The file
holds `samples` rows uniformly spaced in phase [0, 1): phase, qpos (base x made relative to the
cycle start), qvel. Header comment lines carry robot, commanded and measured speed and the cycle
duration.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

_ROBOTS = Path(__file__).parent / "robots"


def reference_path(robot: str) -> Path:
    return _ROBOTS / robot / "reference_gait.csv"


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
