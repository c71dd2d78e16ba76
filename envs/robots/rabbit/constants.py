"""RABBIT constants (units in names or comments). Sources: docs/sources/robot_facts.md section 1.

Values the paper leaves open are chosen here, with the reason, and nowhere else.
"""

from envs.robots.spec import RobotConstants

ROBOT = RobotConstants(
    name="rabbit",
    model_file="rabbit.xml",
    total_mass=32.0,  # kg, set B (12 + 2 x 6.8 + 2 x 3.2)
    base_site="base",  # the hip: torso body origin
    torso_body="torso",
    foot_bodies=("shin_l", "shin_r"),
    foot_sites=("foot_l", "foot_r"),  # foot sphere centres
    foot_geoms=("foot_l", "foot_r"),
    flat_feet=False,
    actuators=("hip_l", "knee_l", "hip_r", "knee_r"),
    # [R] P-CSM: DC motors with 50:1 reducers, peak joint torque ~150 N m (unverified; FROST's
    # optimizer uses 100 N m, RB6 75 N m). The walking probe needed < 130 N m at 1 m/s.
    torque_limit=150.0,
    # hip above the stance contact point: 0.70 m, not 0.75 m, keeps the stance knee away from the
    # straight-leg singularity at 1 m/s (walking probe pitfall 7)
    nominal_base_height=0.70,
    step_duration=0.4,  # s, walking probe (0.398-0.400 s measured steps walked 0-1 m/s)
    swing_clearance=0.06,  # m at T/2, walking probe
    stance_half_spread=0.05,  # m, feet at +/- this about the hip in the initial double support
    # action = (swing x rel. base [m], swing y [m], torso pitch [rad], height offset [m])
    action_low=(-0.45, 0.0, -0.3, -0.10),
    action_high=(0.45, 0.0, 0.3, 0.05),
    # FL gains per output (torso pitch, base height, swing x, swing z): walking probe values
    fl_kp=(400.0, 400.0, 900.0, 900.0),
    fl_kd=(40.0, 40.0, 60.0, 60.0),
    pitch_limit=1.0,  # rad, paper's termination
    min_base_height=0.5,  # m above the stance contact point, paper's termination
    # geometry variants: geom name -> capsule/sphere radius [m]. "ideal" is the XML as written;
    # "real" thickens the links (RABBIT's cross-sections are not published: torso 5 cm, thighs
    # 3.5 cm, shins 3 cm, 2 cm foot spheres are our choice) with identical inertial data.
    variants={
        "ideal": {},
        "real": {"torso": 0.05, "thigh_l": 0.035, "thigh_r": 0.035, "shin_l": 0.03,
                 "shin_r": 0.03, "foot_l": 0.02, "foot_r": 0.02},
    },
    # +y hinges: hip < 0 swings the thigh forward, knee > 0 is flexion
    ik_seed={"hip_l": -0.3, "knee_l": 0.6, "hip_r": -0.3, "knee_r": 0.6},
    shank_length=0.40,  # m, knee to contact point (foot spheres are moved to keep it)
    # |slope| [deg] its envs accept: measured 2026-12-18 (reset, then 3 HL steps of the mid-range
    # action without a simulator failure, both signs, 5 deg grid): 60 deg (the real geometry 55);
    # less a 5 deg margin. The paper tests to 20 deg
    max_slope_deg=50.0,
    # end-to-end baseline PD gains per motor (hip, knee, hip, knee): Siekmann's Cassie hip/knee
    # 100 / 10 (RABBIT's 32 kg is Cassie's)
    joint_pd_gains=((100.0, 100.0, 100.0, 100.0), (10.0, 10.0, 10.0, 10.0)),
)
