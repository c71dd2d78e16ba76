"""A pinocchio twin of a MuJoCo robot, read from the same MJCF file.

pinocchio's MJCF parser reads the robot's bodies, inertials, joints, armature and sites (as
frames) from the file MuJoCo compiles; the world bodies (the mocap ground) are left out of the copy
it parses. MuJoCo joint equalities `<joint joint1=a joint2=b polycoef="c0 c1 0 0 0">` (linear
couplings about the joints' reference positions, q_a - q0_a = c0 + c1 (q_b - q0_b), which
pinocchio's parser does not read) become constraint rows J_eq = e_a - c1 e_b (their velocity
relation, the only part the twin uses) read from the same file.

Coordinates: pinocchio's free-flyer q = (p, quat x y z w, joints), v = (linear velocity of the base
origin in the base frame, angular velocity in the base frame, joint rates). MuJoCo's free joint
has quat w x y z and its linear velocity in the world frame; `state_from_mujoco` converts, and
`mujoco_velocity_map` gives T with v_mj = T v_pin.
"""

import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin


@dataclass(frozen=True)
class Coupling:
    """q[joint] = offset + ratio * q[source] (a MuJoCo joint equality); indices into v."""

    name: str
    v_joint: int
    v_source: int
    offset: float
    ratio: float


def _parse_couplings(root: ET.Element) -> list[tuple[str, str, str, float, float]]:
    out = []
    for eq in root.iter("equality"):
        for j in eq.findall("joint"):
            coef = [float(c) for c in (j.get("polycoef") or "0 1 0 0 0").split()]
            if any(abs(c) > 0 for c in coef[2:]):
                raise ValueError(f"joint equality {j.get('name')!r}: only linear polycoef is supported, got {coef}")
            if j.get("joint2") is None:
                raise ValueError(f"joint equality {j.get('name')!r} fixes one joint; expected a two-joint coupling")
            out.append((j.get("name") or "", j.get("joint1"), j.get("joint2"), coef[0], coef[1]))
    return out


class PinTwin:
    """pinocchio model + data of the robot in `mjcf_path`, with its coupling constraints.

    Attributes: model, data, couplings, J_eq (n_eq, nv), G (nv, nv - n_eq) with J_eq G = 0 (the
    reduced coordinates nu: v = G nu, nu = v without the coupled joints' rates).
    """

    def __init__(self, mjcf_path: str | Path):
        tree = ET.parse(mjcf_path)
        root = tree.getroot()
        world = root.find("worldbody")
        for body in list(world.findall("body")):
            if body.get("mocap") == "true":
                world.remove(body)  # the ground: not part of the robot
        with tempfile.NamedTemporaryFile("w", suffix=".xml", dir=Path(mjcf_path).parent, delete=True) as f:
            tree.write(f.name)  # same folder: relative asset paths keep working
            self.model = pin.buildModelFromMJCF(f.name)
        option = root.find("option")
        gravity = option.get("gravity") if option is not None else None
        # MuJoCo's gravity (default 0 0 -9.81; pinocchio's parser keeps its own default otherwise)
        self.model.gravity.linear = np.array([float(g) for g in (gravity or "0 0 -9.81").split()])
        self.data = self.model.createData()
        nv = self.model.nv
        self.couplings = []
        for name, joint, source, offset, ratio in _parse_couplings(root):
            vj, vs = (int(self.model.joints[self.model.getJointId(n)].idx_v) for n in (joint, source))
            self.couplings.append(Coupling(name, vj, vs, offset, ratio))
        self.J_eq = np.zeros((len(self.couplings), nv))
        for i, c in enumerate(self.couplings):
            self.J_eq[i, c.v_joint], self.J_eq[i, c.v_source] = 1.0, -c.ratio
        dependent = {c.v_joint for c in self.couplings}
        self.free_v = np.array([i for i in range(nv) if i not in dependent])
        self.G = np.zeros((nv, len(self.free_v)))
        for k, i in enumerate(self.free_v):
            self.G[i, k] = 1.0
        for c in self.couplings:
            self.G[c.v_joint] = c.ratio * self.G[c.v_source]

    def frame_id(self, name: str) -> int:
        """Frame index of site/body `name`; raises ValueError naming it."""
        if not self.model.existFrame(name):
            raise ValueError(f"pinocchio model has no frame {name!r}")
        for kind in (pin.FrameType.OP_FRAME, pin.FrameType.BODY, pin.FrameType.JOINT):  # sites first
            if self.model.existFrame(name, kind):
                return int(self.model.getFrameId(name, kind))
        return int(self.model.getFrameId(name))

    @staticmethod
    def state_from_mujoco(qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q, v) in pinocchio's free-flyer convention from MuJoCo's free-joint qpos, qvel."""
        q = np.array(qpos, float)
        q[3:7] = (qpos[4], qpos[5], qpos[6], qpos[3])
        v = np.array(qvel, float)
        R = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
        v[:3] = R.T @ qvel[:3]
        return q, v

    @staticmethod
    def mujoco_velocity_map(q: np.ndarray, nv: int) -> np.ndarray:
        """T (nv, nv) with v_mujoco = T v_pinocchio (base linear velocity rotated to the world)."""
        T = np.eye(nv)
        T[:3, :3] = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
        return T
