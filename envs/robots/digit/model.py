"""Build the Digit MJCF from envs/robots/digit/constants.py (the one source of its numbers).

`python -m envs.robots.digit.model` rewrites envs/robots/digit/digit.xml; a test checks the
committed file equals what this module builds. MuJoCo loads that file (load_digit)
and so does pinocchio (tsl_rl.control.pin_model), so both simulators read the same numbers.

Model (robot_facts section 5.3 option B, "reduced"): free base, per leg hip roll, hip yaw, hip
pitch, knee, tarsus (passive, joint equality tarsus = -knee), toe pitch, toe roll; per arm
shoulder roll, pitch, yaw, elbow. nq = 29, nv = 28, 20 torque motors (ctrl = joint torque, N m).
Collision: robot geoms touch the floor; left-leg geoms also touch right-leg geoms (the legs must
not cross); nothing else collides.
"""

import math
from pathlib import Path

import mujoco
import numpy as np

from envs.robots.digit import constants as C
from envs.robots.spec import SpatialParts

XML_PATH = Path(__file__).parent / C.ROBOT.model_file
SIDES = ("l", "r")
_FLOOR_BIT, _LEFT_LEG_BIT = 1, 2


def mirror_vec(v, side: str):
    """Left-side vector -> `side` (y negated on the right)."""
    return tuple(v) if side == "l" else (v[0], -v[1], *v[2:])


def mirror_euler(e, side: str):
    """Left-side intrinsic x-y-z euler angles -> `side`: (a, b, c) -> (-a, b, -c) on the right."""
    return tuple(e) if side == "l" else (-e[0], e[1], -e[2])


def mirror_inertia(inertia, side: str):
    """Fullinertia (Ixx Iyy Izz Ixy Ixz Iyz) -> `side`: Ixy and Iyz change sign on the right."""
    if side == "l":
        return tuple(inertia)
    ixx, iyy, izz, ixy, ixz, iyz = inertia
    return (ixx, iyy, izz, -ixy, ixz, -iyz)


def mirror_range(rng, side: str):
    """Left-side joint range [lo, hi] -> `side`: [-hi, -lo] on the right."""
    return tuple(rng) if side == "l" else (-rng[1], -rng[0])


def euler_quat(euler_deg) -> np.ndarray:
    """Quaternion (w x y z) of intrinsic x-y-z euler angles in degrees (MuJoCo eulerseq 'xyz')."""
    q = np.zeros(4)
    mujoco.mju_euler2Quat(q, np.radians(np.asarray(euler_deg, float)), "xyz")
    return q


def nominal_qpos(model: mujoco.MjModel, base_height: float = C.ROBOT.nominal_base_height) -> np.ndarray:
    """Qpos of the nominal standing pose: base at (0, 0, base_height), upright, joints of
    constants.NOMINAL (right side negated), tarsus = -knee."""
    q = model.qpos0.copy()
    q[:7] = (0.0, 0.0, base_height, 1.0, 0.0, 0.0, 0.0)
    for side in SIDES:
        sign = 1.0 if side == "l" else -1.0
        for name, angle in C.NOMINAL.items():
            q[model.jnt_qposadr[model.joint(f"{name}_{side}").id]] = sign * angle
        q[model.jnt_qposadr[model.joint(f"tarsus_{side}").id]] = -sign * C.NOMINAL["knee"]
    return q


def four_bar_tarsus(model: mujoco.MjModel, data: mujoco.MjData, side: str) -> float:
    """The tarsus angle [rad] the rigid achilles rod of the real linkage dictates for the knee
    angle in `data.qpos`: the root of |root - anchor| = L0 (the rod length at qpos0, where the
    Agility model's loops close), searched within 0.2 rad of -knee. `data.qpos` is restored."""
    root, anchor = model.site(f"achilles_root_{side}").id, model.site(f"achilles_anchor_{side}").id
    adr = model.jnt_qposadr[model.joint(f"tarsus_{side}").id]
    saved = data.qpos.copy()

    def rod(tarsus):
        data.qpos[adr] = tarsus
        mujoco.mj_kinematics(model, data)
        return float(np.linalg.norm(data.site_xpos[root] - data.site_xpos[anchor]))

    data.qpos[:] = model.qpos0
    length = rod(0.0)
    data.qpos[:] = saved
    knee = saved[model.jnt_qposadr[model.joint(f"knee_{side}").id]]
    lo, hi = -knee - 0.2, -knee + 0.2
    f_lo = rod(lo) - length
    if f_lo * (rod(hi) - length) > 0:
        data.qpos[:] = saved
        raise ValueError(f"four-bar: no closed configuration within 0.2 rad of tarsus = -knee ({-knee:.3f} rad)")
    for _ in range(60):  # bisection to ~1e-18 rad
        mid = 0.5 * (lo + hi)
        f_mid = rod(mid) - length
        if f_mid * f_lo > 0:
            lo, f_lo = mid, f_mid
        else:
            hi = mid
    data.qpos[:] = saved
    mujoco.mj_kinematics(model, data)
    return 0.5 * (lo + hi)


def _add_geoms(body, name: str, side: str, geoms, contype: int, conaffinity: int):
    types = {"box": mujoco.mjtGeom.mjGEOM_BOX, "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
             "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE, "sphere": mujoco.mjtGeom.mjGEOM_SPHERE}
    for i, (kind, size, pos) in enumerate(geoms):
        g = body.add_geom(name=f"{name}_{side}_{i}" if side else f"{name}_{i}", type=types[kind],
                          pos=mirror_vec(pos, side or "l"), contype=contype, conaffinity=conaffinity,
                          rgba=[0.45, 0.45, 0.5, 1])
        g.size[:len(size)] = size
        if kind in ("capsule", "cylinder") and name in ("shin", "tarsus", "elbow"):
            g.quat = euler_quat((0.0, 90.0, 0.0))  # along the body's local x


def _add_limb(torso, bodies, side: str, leg: bool):
    made = {"torso": torso}
    contype = _LEFT_LEG_BIT if (leg and side == "l") else 0
    conaffinity = _FLOOR_BIT | (_LEFT_LEG_BIT if (leg and side == "r") else 0)
    for name, parent, pos, euler, mass, com, inertia, joint, axis_sign in bodies:
        b = made[parent].add_body(name=f"{name}_{side}", pos=mirror_vec(pos, side),
                                  quat=euler_quat(mirror_euler(euler, side)))
        b.mass = mass
        b.ipos = mirror_vec(com, side)
        b.fullinertia = mirror_inertia(inertia, side)
        b.explicitinertial = True
        if joint is not None:
            rng, damping, friction, armature = C.JOINTS[joint]
            b.add_joint(name=f"{joint}_{side}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, axis_sign],
                        range=np.radians(mirror_range(rng, side)), limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                        damping=damping, frictionloss=friction, armature=armature)
        if name in C.COLLISION:
            _add_geoms(b, name, side, C.COLLISION[name], contype, conaffinity)
        made[name] = b
    return made


def build_spec() -> mujoco.MjSpec:
    """The Digit MjSpec (see the module docstring)."""
    spec = mujoco.MjSpec()
    spec.modelname = "digit"
    spec.compiler.degree = False
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.option.timestep = C.ROBOT.physics_dt
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    spec.option.iterations, spec.option.ls_iterations = 50, 20
    spec.option.gravity = [0.0, 0.0, -9.80665]
    # ground: a plane on a mocap body, tilted per MjData for slopes (as the planar worlds)
    ground = spec.worldbody.add_body(name="ground", mocap=True)
    # a mocap body's inertia is unused by MuJoCo; explicit so that pinocchio's MJCF parser
    # (which wants one on every body) reads the file
    ground.mass, ground.inertia, ground.explicitinertial = 1.0, [1.0, 1.0, 1.0], True
    ground.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.1], contype=_FLOOR_BIT,
                    conaffinity=0, friction=C.FLOOR_FRICTION, priority=100, rgba=[0.8, 0.9, 0.8, 1])
    spec.worldbody.add_light(pos=[0, 0, 4], dir=[0, 0, -1])
    torso = spec.worldbody.add_body(name="torso", pos=[0, 0, C.ROBOT.nominal_base_height])
    torso.add_freejoint(name="base")
    torso.mass, torso.ipos, torso.fullinertia = C.TORSO["mass"], C.TORSO["com"], C.TORSO["inertia"]
    torso.explicitinertial = True
    torso.add_site(name="base", size=[0.01, 0, 0])
    _add_geoms(torso, "torso", "", C.COLLISION["torso"], 0, _FLOOR_BIT)
    for side in SIDES:
        leg = _add_limb(torso, C.LEG_BODIES, side, leg=True)
        _add_limb(torso, C.ARM_BODIES, side, leg=False)
        foot = leg["toe_roll"]
        box_q = euler_quat(mirror_euler(C.FOOT_BOX["euler"], side))
        box_pos = np.array(mirror_vec(C.FOOT_BOX["pos"], side))
        half = C.FOOT_BOX["half"]
        contype = _LEFT_LEG_BIT if side == "l" else 0
        conaffinity = _FLOOR_BIT | (_LEFT_LEG_BIT if side == "r" else 0)
        foot.add_geom(name=f"foot_{side}", type=mujoco.mjtGeom.mjGEOM_BOX, size=half, pos=box_pos, quat=box_q,
                      contype=contype, conaffinity=conaffinity, rgba=[0.3, 0.3, 0.35, 1])
        # sole centre: the box's bottom face centre; site x = the box's long axis pointing forward
        # at the nominal pose (-y of the left box, +y of the right one), site z = the sole normal
        down = np.zeros(3)
        mujoco.mju_rotVecQuat(down, np.array([0.0, 0.0, -half[2]]), box_q)
        site_q = np.zeros(4)
        mujoco.mju_mulQuat(site_q, box_q, euler_quat((0.0, 0.0, -90.0 if side == "l" else 90.0)))
        foot.add_site(name=f"sole_{side}", pos=box_pos + down, quat=site_q, size=[0.01, 0, 0])
        root_body, root_pos = C.ACHILLES_ROOT
        leg[root_body].add_site(name=f"achilles_root_{side}", pos=mirror_vec(root_pos, side), size=[0.005, 0, 0])
        anchor_body, anchor_pos = C.ACHILLES_ANCHOR
        leg[anchor_body].add_site(name=f"achilles_anchor_{side}", pos=mirror_vec(anchor_pos, side),
                                  size=[0.005, 0, 0])
        # knee-tarsus four-bar (a parallelogram): tarsus = -knee, stiff (2 ms, 2 x the step)
        spec.add_equality(name=f"four_bar_{side}", type=mujoco.mjtEq.mjEQ_JOINT, name1=f"tarsus_{side}",
                          name2=f"knee_{side}", data=[0.0, -1.0] + [0.0] * 10,
                          solref=[2 * C.ROBOT.physics_dt, 1.0])
    for side in SIDES:
        for motor in C.LEG_MOTORS + C.ARM_MOTORS:
            limit = C.TORQUE_LIMIT.get(motor) or C.TOE_BOX_LIMIT[motor]
            spec.add_actuator(name=f"{motor}_{side}", target=f"{motor}_{side}", trntype=mujoco.mjtTrn.mjTRN_JOINT,
                              ctrlrange=[-limit, limit], ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE)
    return spec


def build_xml() -> str:
    """MJCF text of the Digit model."""
    return build_spec().to_xml()


def load_digit() -> mujoco.MjModel:
    """Compile the committed MJCF."""
    return mujoco.MjModel.from_xml_path(str(XML_PATH))


def make_tsid(model: mujoco.MjModel, twin, cfg, posture_q: np.ndarray):
    """Digit's TSID (tsl_rl.control.tsid.TaskSpaceID on the pinocchio twin `twin` with TSIDConfig
    `cfg`): actuators in ctrl order with their MuJoCo limits, arms held at the posture, toe pitch
    and roll through the toe-motor map, the foot box's sole size."""
    from tsl_rl.control.tsid import TaskSpaceID  # noqa: PLC0415  (imports pinocchio)

    names = [model.joint(model.actuator_trnid[i, 0]).name for i in range(model.nu)]
    toe_pairs = [(names.index(f"toe_pitch_{s}"), names.index(f"toe_roll_{s}")) for s in SIDES]
    arms = [f"{j}_{s}" for s in SIDES for j in C.ARM_MOTORS]
    half = C.FOOT_BOX["half"]  # box y is the sole's long axis
    return TaskSpaceID(twin, cfg, names, model.actuator_ctrlrange[:, 1].copy(), posture_q,
                       foot_frames=C.ROBOT.foot_sites, base_frame=C.ROBOT.base_site, arm_joints=arms,
                       toe_pairs=toe_pairs, toe_map=C.TOE_MOTOR_MAP, toe_motor_limit=C.TOE_MOTOR_LIMIT,
                       sole_half_size=(half[1], half[0]))


# what the 3D core needs of Digit beside its constants (envs.robots.register_robot)
PARTS = SpatialParts(nominal_qpos=nominal_qpos, make_tsid=make_tsid, foot_pitch_joints=("toe_pitch_l", "toe_pitch_r"))


if __name__ == "__main__":
    XML_PATH.write_text(build_xml())
    m = load_digit()
    print(f"wrote {XML_PATH}: nq={m.nq} nv={m.nv} nu={m.nu} mass={m.body_subtreemass[m.body('torso').id]:.3f} kg "
          f"(rounding: {math.isclose(m.body_subtreemass[m.body('torso').id], C.ROBOT.total_mass, abs_tol=0.01)})")
