"""Walker2D constants. Body layout, masses and frictions are gymnasium 1.4's walker2d_v5.xml
(loaded from the installed gymnasium and modified with mujoco.MjSpec in envs/robots/walker2d/model.py):

- timestep 2 ms RK4 -> 1 ms implicitfast (1 kHz torque control, step1/step2 split);
- motors gear 100 with ctrl in [-1, 1] -> gear 1 with ctrl in N m (+/-100 N m, the same limit);
- hip (thigh joint) range [-150, 0] deg, which only lets the thigh swing back -> [-150, 90] deg so
  the swing foot can land ahead of the hip;
- foot contacts get solref (0.002, 1) instead of (0.02, 1): soft-contact creep made the stance
  foot slide 1.3-1.5 cm per step (0.005 still gave up to 11 mm in the start-up steps);
- the floor becomes a plane on a mocap body (per-world slope); sites are added at the hip ("base")
  and at each sole's midpoint (the contact point, see below).

Contact point of a flat foot: the sole midpoint, 0.1 m ahead of the ankle and 0.06 m below the
foot capsule axis. The FL controller holds the stance foot flat with the ankle and keeps the
ground reaction's centre of pressure there (no moment about it), so the robot pivots about that
point like a point-footed one and speed is steered only through foot placement, as in the paper.
"""

from envs.robots.spec import RobotConstants

ROBOT = RobotConstants(
    name="walker2d",
    model_file="gymnasium:walker2d_v5.xml",
    total_mass=23.677,  # kg, capsule volumes x density 1000 (robot_facts.md 2.1)
    base_site="base",  # the hip, 0.2 m below the torso body origin
    torso_body="torso",
    foot_bodies=("foot_left", "foot"),
    foot_sites=("sole_left", "sole_right"),
    foot_geoms=("foot_left_geom", "foot_geom"),
    flat_feet=True,
    actuators=("thigh_left_joint", "leg_left_joint", "foot_left_joint",
               "thigh_joint", "leg_joint", "foot_joint"),
    torque_limit=100.0,  # N m: gymnasium's gear 100 x ctrl 1
    # hip above the sole midpoint; straight leg is 0.95 m hip-ankle + 0.06 m ankle-sole = 1.01 m
    nominal_base_height=0.90,
    step_duration=0.4,  # s, same cadence as RABBIT (similar leg length)
    swing_clearance=0.08,  # m, foot capsules are 6 cm thick
    stance_half_spread=0.05,
    action_low=(-0.50, 0.0, -0.3, -0.10),
    action_high=(0.50, 0.0, 0.3, 0.05),
    # outputs (torso pitch, base height, swing x, swing z, swing foot pitch, stance foot pitch)
    fl_kp=(400.0, 400.0, 900.0, 900.0, 400.0, 400.0),
    fl_kd=(40.0, 40.0, 60.0, 60.0, 40.0, 40.0),
    pitch_limit=1.0,
    min_base_height=0.5,
    variants={"default": {}},
    # gymnasium's leg hinges turn about -y: thigh > 0 swings forward, leg (knee) < 0 is flexion
    ik_seed={"thigh_joint": 0.3, "leg_joint": -0.6, "foot_joint": 0.3,
             "thigh_left_joint": 0.3, "leg_left_joint": -0.6, "foot_left_joint": 0.3},
    shank_length=0.0,
    # |slope| [deg] its envs accept: measured 2026-12-18 (reset, then 3 HL steps of the mid-range
    # action without a simulator failure, both signs, 5 deg grid): 30 deg (its stand pose stops
    # converging at ~34); less a 5 deg margin. The paper tests to 20 deg
    max_slope_deg=25.0,
    # end-to-end baseline PD gains per motor (thigh, leg, foot; right then left): Siekmann's Cassie
    # hip/knee 100 / 10, his foot gain 50 / 5 for the ankles
    joint_pd_gains=((100.0, 100.0, 50.0, 100.0, 100.0, 50.0), (10.0, 10.0, 5.0, 10.0, 10.0, 5.0)),
)
