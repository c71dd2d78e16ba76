<mujoco model="digit">
  <compiler angle="radian" inertiafromgeom="false"/>

  <option timestep="0.001" gravity="0 0 -9.80665" integrator="implicitfast" iterations="50" ls_iterations="20"/>

  <worldbody>
    <light pos="0 0 4"/>
    <body name="ground" mocap="true">
      <geom name="floor" size="0 0 0.1" type="plane" conaffinity="0" priority="100" friction="0.7 0.01 0.005" rgba="0.8 0.9 0.8 1"/>
    </body>
    <body name="torso" pos="0 0 1">
      <inertial pos="0.001637 0.0002 0.259306" quat="0.999882 0.000160655 -0.0153109 -0.00133797" mass="15.0284" diaginertia="0.376166 0.344194 0.0984716"/>
      <joint name="base" type="free"/>
      <geom name="torso_0" size="0.0975 0.087 0.245" pos="0.008 0 0.21" type="box" contype="0" rgba="0.45 0.45 0.5 1"/>
      <geom name="torso_1" size="0.05 0.0325" pos="0.02 0 0.49" type="cylinder" contype="0" rgba="0.45 0.45 0.5 1"/>
      <site name="base" size="0.01"/>
      <body name="hip_roll_l" pos="-0.001 0.091 0" quat="0.694697 0.131892 -0.694697 -0.131892">
        <inertial pos="-0.001967 0.000244 0.031435" quat="0.698229 -0.0219238 -0.0143848 0.715394" mass="0.915088" diaginertia="0.00114812 0.00101759 0.00076529"/>
        <joint name="hip_roll_l" range="-1.0472 1.0472" armature="0.173824" damping="1" frictionloss="1" limited="true"/>
        <body name="hip_yaw_l" pos="-0.0505 0 0.044" quat="0.707107 0 -0.707107 0">
          <inertial pos="1e-05 -0.001945 0.042033" quat="0.705887 0.0152563 -0.0169853 0.707957" mass="0.818753" diaginertia="0.00193142 0.001627 0.000767577"/>
          <joint name="hip_yaw_l" range="-0.698132 0.698132" armature="0.0679" damping="1" frictionloss="1" limited="true"/>
          <body name="hip_pitch_l" pos="0 0.004 0.068" quat="0.270598 0.270598 -0.653281 0.653281">
            <inertial pos="0.060537 0.000521 -0.038857" quat="0.0892178 0.703019 0.095366 0.699078" mass="6.24428" diaginertia="0.0340064 0.033299 0.0115307"/>
            <joint name="hip_pitch_l" range="-1.0472 1.5708" armature="0.120473" damping="1" frictionloss="0.5" axis="0 0 -1" limited="true"/>
            <geom name="hip_pitch_l_0" size="0.05 0.072" pos="0 0 -0.04" type="cylinder" contype="2" rgba="0.45 0.45 0.5 1"/>
            <geom name="hip_pitch_l_1" size="0.05 0.072" pos="0.12 0 -0.04" type="cylinder" contype="2" rgba="0.45 0.45 0.5 1"/>
            <site name="achilles_root_l" pos="0 0 0.046"/>
            <body name="achilles_rod_l" pos="0 0 0.046" quat="0.752692 0.0265893 0.0238029 -0.657405">
              <inertial pos="0.2506 0 0" quat="0.5 0.5 0.5 0.5" mass="0.178148" diaginertia="0.004501 0.004501 3e-06"/>
            </body>
            <body name="knee_l" pos="0.12 0 0.0045" quat="0.707107 0 0 -0.707107">
              <inertial pos="0.045641 0.042154 0.001657" quat="-0.167216 0.690239 0.176024 0.681634" mass="1.22708" diaginertia="0.00702026 0.00607564 0.00166411"/>
              <joint name="knee_l" range="-1.39626 1.01927" armature="0.120473" damping="1" frictionloss="0.5" limited="true"/>
              <body name="shin_l" pos="0.060677 0.047406 0">
                <inertial pos="0.174265 0.010265 0.00107" quat="0.0280548 0.710242 -0.00805869 0.703352" mass="0.895793" diaginertia="0.022795 0.0225481 0.00106995"/>
                <geom name="shin_l_0" size="0.03 0.1715" pos="0.23 0 0" quat="0.707107 0 0.707107 0" type="capsule" contype="2" rgba="0.45 0.45 0.5 1"/>
                <body name="tarsus_l" pos="0.434759 0.02 0" quat="0.622515 0 0 0.782608">
                  <inertial pos="0.100777 -0.029183 0.000678" quat="0.0775034 0.707625 0.0502274 0.700526" mass="1.32286" diaginertia="0.016504 0.0164306 0.000907334"/>
                  <joint name="tarsus_l" range="-0.877901 1.24966" damping="0.1" limited="true"/>
                  <geom name="tarsus_l_0" size="0.02 0.18" pos="0.21 -0.03 0" quat="0.707107 0 0.707107 0" type="capsule" contype="2" rgba="0.45 0.45 0.5 1"/>
                  <body name="heel_spring_l" pos="-0.01766 -0.029456 0.00104" quat="0.209352 0.0109031 -0.0375467 0.977058">
                    <inertial pos="0.049086 0.004739 -4.5e-05" quat="0.504912 0.505969 0.494741 0.494257" mass="0.230018" diaginertia="0.000740328 0.000701002 5.46701e-05"/>
                    <site name="achilles_anchor_l" pos="0.113789 -0.011056 0"/>
                  </body>
                  <body name="toe_a_l" pos="0.059 -0.034 -0.0276" quat="0 0.713495 -0.70066 0">
                    <inertial pos="0.005161 1e-06 -0.002248" quat="0 0.675331 0 0.737515" mass="0.139557" diaginertia="7.43528e-05 5.8e-05 2.86472e-05"/>
                    <body name="toe_a_rod_l" pos="0.057 0 -0.008" quat="0.716517 -0.0108988 0.0154509 -0.697313">
                      <inertial pos="0.171071 0 0" quat="0.5 0.5 0.5 0.5" mass="0.090983" diaginertia="0.001182 0.001182 1e-06"/>
                    </body>
                  </body>
                  <body name="toe_b_l" pos="0.111 -0.034 0.0276" quat="0.713495 0 0 -0.70066">
                    <inertial pos="0.005161 1e-06 -0.002248" quat="0 0.675331 0 0.737515" mass="0.139557" diaginertia="7.43528e-05 5.8e-05 2.86472e-05"/>
                    <body name="toe_b_rod_l" pos="0.057 0 -0.008" quat="0.716979 -0.0201026 -0.0179394 0.696574">
                      <inertial pos="0.142991 0 0" quat="0.5 0.5 0.5 0.5" mass="0.079507" diaginertia="0.000768 0.000768 1e-06"/>
                    </body>
                  </body>
                  <body name="toe_pitch_l" pos="0.408 -0.04 0" quat="0.810297 0 0 0.586019">
                    <inertial pos="-0.000141 2e-06 3e-06" quat="0.707107 0 0 0.707107" mass="0.043881" diaginertia="8e-06 5e-06 4e-06"/>
                    <joint name="toe_pitch_l" range="-0.767945 0.593412" armature="0.066" damping="0.1" limited="true"/>
                    <body name="toe_roll_l" quat="0.707107 0 0.707107 0">
                      <inertial pos="9e-06 -0.028084 -0.023204" quat="0.686347 0.170083 -0.170083 0.686347" mass="0.531283" diaginertia="0.00191487 0.00187 0.000544125"/>
                      <joint name="toe_roll_l" range="-0.645772 0.575959" armature="0.0066" damping="0.1" limited="true"/>
                      <geom name="foot_l" size="0.04 0.1175 0.0115" pos="0 -0.0437 -0.0255" quat="0.866025 -0.5 0 0" type="box" contype="2" rgba="0.3 0.3 0.35 1"/>
                      <site name="sole_l" size="0.01" pos="0 -0.0536593 -0.03125" quat="0.612372 -0.353553 -0.353553 -0.612372"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="shoulder_roll_l" pos="-0.001 0.12 0.4" quat="0.704416 -0.0616284 -0.704416 0.0616284">
        <inertial pos="-0.000819 -0.003158 0.023405" quat="0.797183 0.0222451 -0.0335243 0.602396" mass="0.535396" diaginertia="0.0007569 0.000700085 0.000295016"/>
        <joint name="shoulder_roll_l" range="-1.309 1.309" armature="0.173824" damping="2" frictionloss="2" limited="true"/>
        <body name="shoulder_pitch_l" pos="-0.00317 -0.011055 0.0555" quat="0.609264 0.684584 0.177045 -0.358884">
          <inertial pos="-4.2e-05 -0.061882 -0.073788" quat="0.544822 0.838549 0.00141069 -0.00163215" mass="1.44036" diaginertia="0.00676101 0.00668785 0.00117714"/>
          <joint name="shoulder_pitch_l" range="-2.53073 2.53073" armature="0.173824" damping="2" frictionloss="2" axis="0 0 -1" limited="true"/>
          <body name="shoulder_yaw_l" pos="0 -0.165 -0.1" quat="0.707107 0.707107 0 0">
            <inertial pos="-3e-05 0.001937 0.11407" quat="0.697261 -0.000769063 0.000904833 0.716816" mass="1.06539" diaginertia="0.00700306 0.00696697 0.000672964"/>
            <joint name="shoulder_yaw_l" range="-1.74533 1.74533" armature="0.0679" damping="2" frictionloss="2" limited="true"/>
            <body name="elbow_l" pos="0 -0.0385 0.185" quat="0.69352 0.69352 -0.13795 0.13795">
              <inertial pos="0.107996 0.000521 -0.017765" quat="0.0155295 0.758388 0.0205611 0.651294" mass="0.550582" diaginertia="0.00965176 0.00956386 0.000261375"/>
              <joint name="elbow_l" range="-1.35263 1.35263" armature="0.173824" damping="2" frictionloss="2" limited="true"/>
              <geom name="elbow_l_0" size="0.013 0.1565" pos="0.2 0 -0.03" quat="0.707107 0 0.707107 0" type="capsule" contype="0" rgba="0.45 0.45 0.5 1"/>
              <geom name="elbow_l_1" size="0.015" pos="0.37937 0 -0.061912" contype="0" rgba="0.45 0.45 0.5 1"/>
            </body>
          </body>
        </body>
      </body>
      <body name="hip_roll_r" pos="-0.001 -0.091 0" quat="0.694697 -0.131892 -0.694697 0.131892">
        <inertial pos="-0.001967 -0.000244 0.031435" quat="0.715394 -0.0143848 -0.0219238 0.698229" mass="0.915088" diaginertia="0.00114812 0.00101759 0.00076529"/>
        <joint name="hip_roll_r" range="-1.0472 1.0472" armature="0.173824" damping="1" frictionloss="1" limited="true"/>
        <body name="hip_yaw_r" pos="-0.0505 0 0.044" quat="0.707107 0 -0.707107 0">
          <inertial pos="1e-05 0.001945 0.042033" quat="0.707957 -0.0169853 0.0152563 0.705887" mass="0.818753" diaginertia="0.00193142 0.001627 0.000767577"/>
          <joint name="hip_yaw_r" range="-0.698132 0.698132" armature="0.0679" damping="1" frictionloss="1" limited="true"/>
          <body name="hip_pitch_r" pos="0 -0.004 0.068" quat="0.270598 -0.270598 -0.653281 -0.653281">
            <inertial pos="0.060537 -0.000521 -0.038857" quat="-0.0892178 0.703019 -0.095366 0.699078" mass="6.24428" diaginertia="0.0340064 0.033299 0.0115307"/>
            <joint name="hip_pitch_r" range="-1.5708 1.0472" armature="0.120473" damping="1" frictionloss="0.5" axis="0 0 -1" limited="true"/>
            <geom name="hip_pitch_r_0" size="0.05 0.072" pos="0 0 -0.04" type="cylinder" contype="0" conaffinity="3" rgba="0.45 0.45 0.5 1"/>
            <geom name="hip_pitch_r_1" size="0.05 0.072" pos="0.12 0 -0.04" type="cylinder" contype="0" conaffinity="3" rgba="0.45 0.45 0.5 1"/>
            <site name="achilles_root_r" pos="0 0 0.046"/>
            <body name="achilles_rod_r" pos="0 0 0.046" quat="0.752692 -0.0265893 0.0238029 0.657405">
              <inertial pos="0.2506 0 0" quat="0.5 0.5 0.5 0.5" mass="0.178148" diaginertia="0.004501 0.004501 3e-06"/>
            </body>
            <body name="knee_r" pos="0.12 0 0.0045" quat="0.707107 0 0 0.707107">
              <inertial pos="0.045641 -0.042154 0.001657" quat="0.167216 0.690239 -0.176024 0.681634" mass="1.22708" diaginertia="0.00702026 0.00607564 0.00166411"/>
              <joint name="knee_r" range="-1.01927 1.39626" armature="0.120473" damping="1" frictionloss="0.5" limited="true"/>
              <body name="shin_r" pos="0.060677 -0.047406 0">
                <inertial pos="0.174265 -0.010265 0.00107" quat="-0.0280548 0.710242 0.00805869 0.703352" mass="0.895793" diaginertia="0.022795 0.0225481 0.00106995"/>
                <geom name="shin_r_0" size="0.03 0.1715" pos="0.23 0 0" quat="0.707107 0 0.707107 0" type="capsule" contype="0" conaffinity="3" rgba="0.45 0.45 0.5 1"/>
                <body name="tarsus_r" pos="0.434759 -0.02 0" quat="0.622515 0 0 -0.782608">
                  <inertial pos="0.100777 0.029183 0.000678" quat="-0.0775034 0.707625 -0.0502274 0.700526" mass="1.32286" diaginertia="0.016504 0.0164306 0.000907334"/>
                  <joint name="tarsus_r" range="-1.24966 0.877901" damping="0.1" limited="true"/>
                  <geom name="tarsus_r_0" size="0.02 0.18" pos="0.21 0.03 0" quat="0.707107 0 0.707107 0" type="capsule" contype="0" conaffinity="3" rgba="0.45 0.45 0.5 1"/>
                  <body name="heel_spring_r" pos="-0.01766 0.029456 0.00104" quat="0.209352 -0.0109031 -0.0375467 -0.977058">
                    <inertial pos="0.049086 -0.004739 -4.5e-05" quat="0.494257 0.494741 0.505969 0.504912" mass="0.230018" diaginertia="0.000740328 0.000701002 5.46701e-05"/>
                    <site name="achilles_anchor_r" pos="0.113789 0.011056 0"/>
                  </body>
                  <body name="toe_a_r" pos="0.059 0.034 -0.0276" quat="0 -0.713495 -0.70066 0">
                    <inertial pos="0.005161 -1e-06 -0.002248" quat="0 0.675331 0 0.737515" mass="0.139557" diaginertia="7.43528e-05 5.8e-05 2.86472e-05"/>
                    <body name="toe_a_rod_r" pos="0.057 0 -0.008" quat="0.716517 0.0108988 0.0154509 0.697313">
                      <inertial pos="0.171071 0 0" quat="0.5 0.5 0.5 0.5" mass="0.090983" diaginertia="0.001182 0.001182 1e-06"/>
                    </body>
                  </body>
                  <body name="toe_b_r" pos="0.111 0.034 0.0276" quat="0.713495 0 0 0.70066">
                    <inertial pos="0.005161 -1e-06 -0.002248" quat="0 0.675331 0 0.737515" mass="0.139557" diaginertia="7.43528e-05 5.8e-05 2.86472e-05"/>
                    <body name="toe_b_rod_r" pos="0.057 0 -0.008" quat="0.716979 0.0201026 -0.0179394 -0.696574">
                      <inertial pos="0.142991 0 0" quat="0.5 0.5 0.5 0.5" mass="0.079507" diaginertia="0.000768 0.000768 1e-06"/>
                    </body>
                  </body>
                  <body name="toe_pitch_r" pos="0.408 0.04 0" quat="0.810297 0 0 -0.586019">
                    <inertial pos="-0.000141 -2e-06 3e-06" quat="0.707107 0 0 0.707107" mass="0.043881" diaginertia="8e-06 5e-06 4e-06"/>
                    <joint name="toe_pitch_r" range="-0.593412 0.767945" armature="0.066" damping="0.1" limited="true"/>
                    <body name="toe_roll_r" quat="0.707107 0 0.707107 0">
                      <inertial pos="9e-06 0.028084 -0.023204" quat="0.686347 -0.170083 0.170083 0.686347" mass="0.531283" diaginertia="0.00191487 0.00187 0.000544125"/>
                      <joint name="toe_roll_r" range="-0.575959 0.645772" armature="0.0066" damping="0.1" limited="true"/>
                      <geom name="foot_r" size="0.04 0.1175 0.0115" pos="0 0.0437 -0.0255" quat="0.866025 0.5 0 0" type="box" contype="0" conaffinity="3" rgba="0.3 0.3 0.35 1"/>
                      <site name="sole_r" size="0.01" pos="0 0.0536593 -0.03125" quat="0.612372 0.353553 -0.353553 0.612372"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="shoulder_roll_r" pos="-0.001 -0.12 0.4" quat="0.704416 0.0616284 -0.704416 -0.0616284">
        <inertial pos="-0.000819 0.003158 0.023405" quat="0.602396 -0.0335243 0.0222451 0.797183" mass="0.535396" diaginertia="0.0007569 0.000700085 0.000295016"/>
        <joint name="shoulder_roll_r" range="-1.309 1.309" armature="0.173824" damping="2" frictionloss="2" limited="true"/>
        <body name="shoulder_pitch_r" pos="-0.00317 0.011055 0.0555" quat="0.609264 -0.684584 0.177045 0.358884">
          <inertial pos="-4.2e-05 0.061882 -0.073788" quat="0.838549 0.544822 0.00163215 -0.00141069" mass="1.44036" diaginertia="0.00676101 0.00668785 0.00117714"/>
          <joint name="shoulder_pitch_r" range="-2.53073 2.53073" armature="0.173824" damping="2" frictionloss="2" axis="0 0 -1" limited="true"/>
          <body name="shoulder_yaw_r" pos="0 0.165 -0.1" quat="0.707107 -0.707107 0 0">
            <inertial pos="-3e-05 -0.001937 0.11407" quat="0.716816 0.000904833 -0.000769063 0.697261" mass="1.06539" diaginertia="0.00700306 0.00696697 0.000672964"/>
            <joint name="shoulder_yaw_r" range="-1.74533 1.74533" armature="0.0679" damping="2" frictionloss="2" limited="true"/>
            <body name="elbow_r" pos="0 0.0385 0.185" quat="0.69352 -0.69352 -0.13795 -0.13795">
              <inertial pos="0.107996 -0.000521 -0.017765" quat="-0.0155295 0.758388 -0.0205611 0.651294" mass="0.550582" diaginertia="0.00965176 0.00956386 0.000261375"/>
              <joint name="elbow_r" range="-1.35263 1.35263" armature="0.173824" damping="2" frictionloss="2" limited="true"/>
              <geom name="elbow_r_0" size="0.013 0.1565" pos="0.2 0 -0.03" quat="0.707107 0 0.707107 0" type="capsule" contype="0" rgba="0.45 0.45 0.5 1"/>
              <geom name="elbow_r_1" size="0.015" pos="0.37937 0 -0.061912" contype="0" rgba="0.45 0.45 0.5 1"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <equality>
    <joint name="four_bar_l" joint1="tarsus_l" joint2="knee_l" polycoef="0 -1 0 0 0" solref="0.002"/>
    <joint name="four_bar_r" joint1="tarsus_r" joint2="knee_r" polycoef="0 -1 0 0 0" solref="0.002"/>
  </equality>

  <actuator>
    <general name="hip_roll_l" joint="hip_roll_l" ctrlrange="-126.68 126.68" ctrllimited="true"/>
    <general name="hip_yaw_l" joint="hip_yaw_l" ctrlrange="-79.18 79.18" ctrllimited="true"/>
    <general name="hip_pitch_l" joint="hip_pitch_l" ctrlrange="-216.93 216.93" ctrllimited="true"/>
    <general name="knee_l" joint="knee_l" ctrlrange="-231.32 231.32" ctrllimited="true"/>
    <general name="toe_pitch_l" joint="toe_pitch_l" ctrlrange="-79.8 79.8" ctrllimited="true"/>
    <general name="toe_roll_l" joint="toe_roll_l" ctrlrange="-25.35 25.35" ctrllimited="true"/>
    <general name="shoulder_roll_l" joint="shoulder_roll_l" ctrlrange="-126.68 126.68" ctrllimited="true"/>
    <general name="shoulder_pitch_l" joint="shoulder_pitch_l" ctrlrange="-126.68 126.68" ctrllimited="true"/>
    <general name="shoulder_yaw_l" joint="shoulder_yaw_l" ctrlrange="-79.18 79.18" ctrllimited="true"/>
    <general name="elbow_l" joint="elbow_l" ctrlrange="-126.68 126.68" ctrllimited="true"/>
    <general name="hip_roll_r" joint="hip_roll_r" ctrlrange="-126.68 126.68" ctrllimited="true"/>
    <general name="hip_yaw_r" joint="hip_yaw_r" ctrlrange="-79.18 79.18" ctrllimited="true"/>
    <general name="hip_pitch_r" joint="hip_pitch_r" ctrlrange="-216.93 216.93" ctrllimited="true"/>
    <general name="knee_r" joint="knee_r" ctrlrange="-231.32 231.32" ctrllimited="true"/>
    <general name="toe_pitch_r" joint="toe_pitch_r" ctrlrange="-79.8 79.8" ctrllimited="true"/>
    <general name="toe_roll_r" joint="toe_roll_r" ctrlrange="-25.35 25.35" ctrllimited="true"/>
    <general name="shoulder_roll_r" joint="shoulder_roll_r" ctrlrange="-126.68 126.68" ctrllimited="true"/>
    <general name="shoulder_pitch_r" joint="shoulder_pitch_r" ctrlrange="-126.68 126.68" ctrllimited="true"/>
    <general name="shoulder_yaw_r" joint="shoulder_yaw_r" ctrlrange="-79.18 79.18" ctrllimited="true"/>
    <general name="elbow_r" joint="elbow_r" ctrlrange="-126.68 126.68" ctrllimited="true"/>
  </actuator>
</mujoco>
