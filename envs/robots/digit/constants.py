"""Digit v3 constants (data only). Source: docs/sources/robot_facts.md section 3, whose numbers come
from the Agility-exported Digit v3 MJCF (osudrl/roadrunner `digit-v3-new.xml`, "DG1") and its
LLAPI limits ("DG2"). Units: m, kg, kg m^2, degrees where a name says `_deg`, N m, rad/s.

Left side only; the right side follows the mirror rule (envs.robots.digit.model.mirror_*):
body pos y -> -y, euler (a, b, c) -> (-a, b, -c), CoM y -> -y, Ixy and Iyz change sign, joint
ranges [lo, hi] -> [-hi, -lo], joint axes unchanged in the local frames, nominal angles negated.

The model built from these tables is the "reduced" model of robot_facts section 5.3 option B
(documented in envs/robots/digit/README.md):
- shin and heel springs rigid, the achilles rod dropped, knee-tarsus four-bar replaced by the joint
  equality tarsus = -knee (the four-bar is a parallelogram; tests/test_digit.py measures the error);
- toe motors A/B, their cranks and rods dropped; toe pitch and toe roll actuated directly, with the
  reflected armature and the exact motor torque limits as a linear map (TOE_MOTOR_MAP);
- the masses of dropped parts are kept as jointless bodies welded to their parents at qpos0.
"""

from envs.robots.spec import SpatialConstants

# ----------------------------------------------------------------------------------- bodies
# name: (parent, pos m, euler deg (intrinsic x-y-z), mass kg, CoM m, fullinertia (Ixx Iyy Izz Ixy Ixz Iyz))
TORSO = dict(mass=15.028392, com=(0.001637, 0.000200, 0.259306),
             inertia=(0.375905, 0.344194, 0.098732, -8.777e-5, 0.0084986, 6.622e-5))

# joint: the body's local z axis at its origin (sign -1: -z); None = welded (no joint)
LEG_BODIES = (
    # body, parent, pos, euler, mass, com, fullinertia, joint, axis sign
    ("hip_roll", "torso", (-0.001, 0.091, 0.0), (21.5, -90.0, 0.0), 0.915088,
     (-0.001967, 0.000244, 0.031435), (0.001017, 0.001148, 0.000766, -3e-6, 1.3e-5, -4e-6), "hip_roll", 1),
    ("hip_yaw", "hip_roll", (-0.0505, 0.0, 0.044), (0.0, -90.0, 0.0), 0.818753,
     (1e-5, -0.001945, 0.042033), (0.001627, 0.001929, 0.00077, -1e-6, 2e-6, 5.3e-5), "hip_yaw", 1),
    ("hip_pitch", "hip_yaw", (0.0, 0.004, 0.068), (90.0, 0.0, 135.0), 6.244279,
     (0.060537, 0.000521, -0.038857), (0.011533, 0.033345, 0.033958, -0.000171, 0.000148, 0.000178),
     "hip_pitch", -1),
    ("achilles_rod", "hip_pitch", (0.0, 0.0, 0.046), (4.09, 0.05, -82.27), 0.178148,
     (0.2506, 0.0, 0.0), (3e-6, 0.004501, 0.004501, 0.0, 0.0, 0.0), None, 1),
    ("knee", "hip_pitch", (0.12, 0.0, 0.0045), (0.0, 0.0, -90.0), 1.227077,
     (0.045641, 0.042154, 0.001657), (0.002643, 0.005098, 0.007019, -0.001832, 6.6e-5, 4.5e-5), "knee", 1),
    ("shin", "knee", (0.060677, 0.047406, 0.0), (0.0, 0.0, 0.0), 0.895793,
     (0.174265, 0.010265, 0.00107), (0.001128, 0.022492, 0.022793, 0.001098, 0.000196, -3e-6), None, 1),
    ("tarsus", "shin", (0.434759, 0.02, 0.0), (0.0, 0.0, 103.0), 1.322865,
     (0.100777, -0.029183, 0.000678), (0.000932, 0.016409, 0.016501, 0.00061, 0.000102, 9e-6), "tarsus", 1),
    ("heel_spring", "tarsus", (-0.01766, -0.029456, 0.00104), (4.47, 0.32, 155.8), 0.230018,
     (0.049086, 0.004739, -4.5e-5), (5.5e-5, 0.00074, 0.000701, 1.5e-5, 1e-6, 0.0), None, 1),
    ("toe_a", "tarsus", (0.059, -0.034, -0.0276), (180.0, 0.0, 88.96), 0.139557,
     (0.005161, 1e-6, -0.002248), (2.9e-5, 5.8e-5, 7.4e-5, 0.0, -4e-6, 0.0), None, 1),
    ("toe_a_rod", "toe_a", (0.057, 0.0, -0.008), (0.34, 2.14, -88.45), 0.090983,
     (0.171071, 0.0, 0.0), (1e-6, 0.001182, 0.001182, 0.0, 0.0, 0.0), None, 1),
    ("toe_b", "tarsus", (0.111, -0.034, 0.0276), (0.0, 0.0, -88.96), 0.139557,
     (0.005161, 1e-6, -0.002248), (2.9e-5, 5.8e-5, 7.4e-5, 0.0, -4e-6, 0.0), None, 1),
    ("toe_b_rod", "toe_b", (0.057, 0.0, -0.008), (-0.22, -3.08, 88.34), 0.079507,
     (0.142991, 0.0, 0.0), (1e-6, 0.000768, 0.000768, 0.0, 0.0, 0.0), None, 1),
    ("toe_pitch", "tarsus", (0.408, -0.04, 0.0), (0.0, 0.0, 71.75), 0.043881,
     (-0.000141, 2e-6, 3e-6), (5e-6, 8e-6, 4e-6, 0.0, 0.0, 0.0), "toe_pitch", 1),
    ("toe_roll", "toe_pitch", (0.0, 0.0, 0.0), (0.0, 90.0, 0.0), 0.531283,
     (9e-6, -0.028084, -0.023204), (0.00187, 0.001616, 0.000843, 0.0, 0.0, 0.000566), "toe_roll", 1),
)
ARM_BODIES = (
    ("shoulder_roll", "torso", (-0.001, 0.12, 0.4), (-10.0, -90.0, 0.0), 0.535396,
     (-0.000819, -0.003158, 0.023405), (0.000704, 0.00075, 0.000298, 1.4e-5, 1.2e-5, 3.5e-5), "shoulder_roll", 1),
    ("shoulder_pitch", "shoulder_roll", (-0.00317, -0.011055, 0.0555), (90.0, -16.0, -45.0), 1.440357,
     (-4.2e-5, -0.061882, -0.073788), (0.006761, 0.002087, 0.005778, -6e-6, -3e-6, -0.002046),
     "shoulder_pitch", -1),
    ("shoulder_yaw", "shoulder_pitch", (0.0, -0.165, -0.1), (90.0, 0.0, 0.0), 1.065387,
     (-3e-5, 0.001937, 0.11407), (0.006967, 0.007003, 0.000673, -1e-6, -1e-6, -1.5e-5), "shoulder_yaw", 1),
    ("elbow", "shoulder_yaw", (0.0, -0.0385, 0.185), (90.0, 0.0, 22.5), 0.550582,
     (0.107996, 0.000521, -0.017765), (0.000476, 0.009564, 0.009437, -2.9e-5, 0.001403, 9e-6), "elbow", 1),
)

# ----------------------------------------------------------------------------------- joints
# name: (range deg, damping N m s/rad, frictionloss N m, armature kg m^2)
JOINTS = {
    "hip_roll": ((-60.0, 60.0), 1.0, 1.0, 0.173824),
    "hip_yaw": ((-40.0, 40.0), 1.0, 1.0, 0.0679),
    "hip_pitch": ((-60.0, 90.0), 1.0, 0.5, 0.120473),
    "knee": ((-80.0, 58.4), 1.0, 0.5, 0.120473),
    "tarsus": ((-50.3, 71.6), 0.1, 0.0, 0.0),  # passive, follows the knee (equality)
    # toe pitch/roll: passive in the Agility tree, actuated here through TOE_MOTOR_MAP; armature =
    # the toe motors' 0.036089 kg m^2 reflected through the linkage (robot_facts 3.5)
    "toe_pitch": ((-44.0, 34.0), 0.1, 0.0, 0.066),
    "toe_roll": ((-37.0, 33.0), 0.1, 0.0, 0.0066),
    "shoulder_roll": ((-75.0, 75.0), 2.0, 2.0, 0.173824),
    "shoulder_pitch": ((-145.0, 145.0), 2.0, 2.0, 0.173824),
    "shoulder_yaw": ((-100.0, 100.0), 2.0, 2.0, 0.0679),
    "elbow": ((-77.5, 77.5), 2.0, 2.0, 0.173824),
}

# joint torque limits [N m] at the joint (DG2 output_torque_limit); toes: see TOE_MOTOR_MAP
TORQUE_LIMIT = {
    "hip_roll": 126.68, "hip_yaw": 79.18, "hip_pitch": 216.93, "knee": 231.32,
    "shoulder_roll": 126.68, "shoulder_pitch": 126.68, "shoulder_yaw": 79.18, "elbow": 126.68,
}
# joint speed limits [rad/s] (DG2), reported by the model tests, not enforced by MuJoCo
SPEED_LIMIT = {"hip_roll": 4.5814, "hip_yaw": 7.3303, "hip_pitch": 8.5084, "knee": 8.5084,
               "toe": 11.5191, "shoulder_roll": 4.5814, "shoulder_pitch": 4.5814,
               "shoulder_yaw": 7.3303, "elbow": 4.5814}
# toe differential at qpos0: d(pitch, roll)/d(A, B) = J; motor torques tau_AB = J^T tau_pr with
# |tau_A|, |tau_B| <= TOE_MOTOR_LIMIT. Pure pitch <= 80 N m, pure roll <= 25 N m.
TOE_MOTOR_MAP = ((-0.526, 0.520), (1.656, 1.656))
TOE_MOTOR_LIMIT = 41.98  # N m at each toe motor output (gear 50 x 0.8395)
# MuJoCo clamps the toe actuators to the box these limits span; the TSID enforces the exact
# diamond |J^T tau_pr| <= TOE_MOTOR_LIMIT
TOE_BOX_LIMIT = {"toe_pitch": 79.8, "toe_roll": 25.35}

LEG_MOTORS = ("hip_roll", "hip_yaw", "hip_pitch", "knee", "toe_pitch", "toe_roll")
ARM_MOTORS = ("shoulder_roll", "shoulder_pitch", "shoulder_yaw", "elbow")

# ----------------------------------------------------------------------------------- geometry
FOOT_BOX = dict(half=(0.04, 0.1175, 0.0115), pos=(0.0, -0.0437, -0.0255), euler=(-60.0, 0.0, 0.0))
ACHILLES_ROOT = ("hip_pitch", (0.0, 0.0, 0.046))  # ball joint of the achilles rod, in hip_pitch
ACHILLES_ANCHOR = ("heel_spring", (0.113789, -0.011056, 0.0))  # rod end on the heel spring
# collision primitives (robot_facts 3.6): body -> list of (type, size, pos, euler or fromto)
COLLISION = {
    "torso": [("box", (0.0975, 0.087, 0.245), (0.008, 0.0, 0.21)),
              ("cylinder", (0.05, 0.0325), (0.02, 0.0, 0.49))],
    "hip_pitch": [("cylinder", (0.05, 0.072), (0.0, 0.0, -0.04)),
                  ("cylinder", (0.05, 0.072), (0.12, 0.0, -0.04))],
    "shin": [("capsule", (0.03, 0.1715), (0.23, 0.0, 0.0))],  # along local x
    "tarsus": [("capsule", (0.02, 0.18), (0.21, -0.03, 0.0))],  # along local x
    "elbow": [("capsule", (0.013, 0.1565), (0.2, 0.0, -0.03)),  # forearm along local x (design)
              ("sphere", (0.015,), (0.37937, 0.0, -0.061912))],  # hand
}
FLOOR_FRICTION = (0.7, 0.01, 0.005)

# ----------------------------------------------------------------------------------- pose
# nominal standing pose (DG2 reset_qpos, left side, rad); the right side is the negation.
# Springs (shin 0.0015, heel 0.0005) are rigid in this model; tarsus = -knee replaces -0.2315.
NOMINAL = {"hip_roll": 0.3330, "hip_yaw": -0.0266, "hip_pitch": 0.1924, "knee": 0.2290,
           "toe_pitch": -0.0035, "toe_roll": -0.0555,
           "shoulder_roll": -0.1055, "shoulder_pitch": 0.8949, "shoulder_yaw": -0.0086, "elbow": 0.0448}


ROBOT = SpatialConstants(
    name="digit",
    model_file="digit.xml",
    total_mass=47.93,  # kg, sum of the DG1 masses (checked against the compiled model)
    nominal_base_height=1.00,  # m, torso origin above flat ground in the nominal pose
    physics_dt=0.001,  # s; Agility's model uses 0.5 ms for its stiff rods and springs
    torso_body="torso",
    base_site="base",  # torso origin (the IMU)
    foot_bodies=("toe_roll_l", "toe_roll_r"),
    foot_sites=("sole_l", "sole_r"),  # sole centres, x forward, z sole normal
    foot_geoms=("foot_l", "foot_r"),
    pitch_limit=1.0,  # rad, paper's termination
    min_base_height=0.5,  # m
    speed_range_x=(-1.0, 1.5),  # m/s, paper's commands
    speed_range_y=(-0.5, 0.5),
    # the task-space gait (envs/spatial_core.py's SpatialConfig reads these as its defaults)
    step_duration=0.4,  # s, T
    swing_clearance=0.08,  # m above the start-end line at T/2
    gait_height=0.97,  # m, the gait's base height above the stance sole (0.03 below the stand)
    touchdown_min_phase=0.5,  # a swing-foot contact before this phase is not a touchdown
    # HL action (p_sw_x, p_sw_y rel. CoM [m], torso pitch [rad], dh [m]) in the left-stance frame
    # (the swing foot is the right one: p_sw_y < 0)
    action_low=(-0.6, -0.6, -0.2, -0.10),
    action_high=(0.6, 0.05, 0.2, 0.05),
    min_step_width=0.10,  # m, swing landing at least this far beside the stance sole
    variants={"nominal": {}},  # one geometry: the committed MJCF
    # |slope| [deg] its envs accept: measured 2026-12-18 (reset, then 3 HL steps of the mid-range
    # action without a simulator failure, both signs, 5 deg grid): 55; less a 5 deg margin. The
    # paper tests to 10 deg
    max_slope_deg=50.0,
)
