<!--
RABBIT: planar five-link biped with point feet (Chevallereau et al., IEEE CSM 2003).
Written by tsl-rl from the as-built parameter set ("set B") tabulated in
docs/sources/robot_facts.md section 1.1 (lengths, masses, pitch inertias, CoM offsets) and
the reflected rotor inertia n^2 J_rot = 50^2 * 3.32e-4 = 0.83 kg m^2 on the actuated joints.
This file is the "ideal" geometry variant (very thin links, point contact); the "real" variant
is derived from it by envs/robots/__init__.py (thicker links, 2 cm foot spheres).

Conventions: all hinges rotate about +y. Positive torso pitch leans forward; positive hip or knee
angle swings the distal link backward (positive knee = human-like flexion). The torso body origin
is the hip ("base"). Only Iyy matters in the plane; Ixx = Iyy and a small Izz keep MuJoCo's
triangle inequality.
-->
<mujoco model="rabbit">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast" gravity="0 0 -9.81"/>
  <default>
    <joint armature="0.83" damping="0" limited="true"/>
    <!-- robot geoms collide only with the ground (contype 1 vs ground conaffinity 1) -->
    <!-- solref 5 ms (default 20 ms): stiffer contact, 3x less soft-contact creep of the stance
         foot (walking probe); robot_facts 5.1 suggests 2-5 ms to approach rigid impacts -->
    <geom contype="1" conaffinity="0" condim="3" friction="1 0.005 0.0001" solref="0.005 1" rgba="0.7 0.5 0.3 1"/>
    <motor ctrllimited="true" ctrlrange="-150 150"/>
  </default>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <!-- the ground is a mocap body so every MjData can carry its own slope (mocap_quat) -->
    <body name="ground" mocap="true">
      <geom name="floor" type="plane" size="0 0 0.1" contype="0" conaffinity="1" rgba="0.8 0.9 0.8 1"/>
    </body>
    <body name="torso" pos="0 0 0.8">
      <joint name="rootx" type="slide" axis="1 0 0" armature="0" limited="false"/>
      <joint name="rootz" type="slide" axis="0 0 1" armature="0" limited="false"/>
      <joint name="rooty" type="hinge" axis="0 1 0" armature="0" limited="false"/>
      <inertial pos="0 0 0.24" mass="12" diaginertia="1.33 1.33 0.01"/>
      <geom name="torso" type="capsule" fromto="0 0 0 0 0 0.63" size="0.005"/>
      <site name="base" pos="0 0 0" size="0.01"/>
      <body name="thigh_l">
        <joint name="hip_l" type="hinge" axis="0 1 0" range="-2.0 2.0"/>
        <inertial pos="0 0 -0.11" mass="6.8" diaginertia="0.47 0.47 0.01"/>
        <geom name="thigh_l" type="capsule" fromto="0 0 0 0 0 -0.4" size="0.005"/>
        <body name="shin_l" pos="0 0 -0.4">
          <!-- knee stop at 0 rad against hyperextension (a design choice: RABBIT's stops are not published) -->
          <joint name="knee_l" type="hinge" axis="0 1 0" range="0 2.5"/>
          <inertial pos="0 0 -0.24" mass="3.2" diaginertia="0.2 0.2 0.01"/>
          <geom name="shin_l" type="capsule" fromto="0 0 0 0 0 -0.39" size="0.005"/>
          <!-- sphere centre 0.4 - r below the knee so the contact point stays 0.40 m from the knee -->
          <geom name="foot_l" type="sphere" pos="0 0 -0.395" size="0.005" rgba="0.2 0.2 0.8 1"/>
          <site name="foot_l" pos="0 0 -0.395" size="0.006"/>
        </body>
      </body>
      <body name="thigh_r">
        <joint name="hip_r" type="hinge" axis="0 1 0" range="-2.0 2.0"/>
        <inertial pos="0 0 -0.11" mass="6.8" diaginertia="0.47 0.47 0.01"/>
        <geom name="thigh_r" type="capsule" fromto="0 0 0 0 0 -0.4" size="0.005"/>
        <body name="shin_r" pos="0 0 -0.4">
          <joint name="knee_r" type="hinge" axis="0 1 0" range="0 2.5"/>
          <inertial pos="0 0 -0.24" mass="3.2" diaginertia="0.2 0.2 0.01"/>
          <geom name="shin_r" type="capsule" fromto="0 0 0 0 0 -0.39" size="0.005"/>
          <geom name="foot_r" type="sphere" pos="0 0 -0.395" size="0.005" rgba="0.8 0.2 0.2 1"/>
          <site name="foot_r" pos="0 0 -0.395" size="0.006"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="hip_l" joint="hip_l"/>
    <motor name="knee_l" joint="knee_l"/>
    <motor name="hip_r" joint="hip_r"/>
    <motor name="knee_r" joint="knee_r"/>
  </actuator>
</mujoco>
