<!--
  Kinova Gen3 (7 DoF, vision bracelet) with a Robotiq 2F-85-like parallel gripper, written for RoboSubtask.

  Kinematics: the kortex_description URDF joint origins (every body frame below is the URDF link frame, so the
  joint angles follow the Kortex API convention: zero = arm straight up, same signs). Masses, centres of mass and
  inertias: the same URDF. Limits, torques and speeds: Kinova's Gen3 user guide. Sources and derived numbers are
  listed in README.md next to this file. Primitive geoms only (cheap to render on software GL).

  Geom groups: 2 = visual (no contact), 3 = collision. Names carry no prefix; attach with MjSpec (see gen3.py).
-->
<mujoco model="kinova_gen3">
  <compiler angle="radian" autolimits="true"/>
  <!-- Euler, not implicitfast: implicitfast integrates the servos' kv with M + dt kv while the contact solver
       sizes forces with M, so a held object slips whenever the arm accelerates (issue 13; README.md, "Grasp
       dynamics"). Euler keeps actuator damping explicit (dt M^-1 kv <= 0.99 over random poses with the 0.2
       armature, stable below 2); joint damping, as on the fingers, stays implicit in both. -->
  <option timestep="0.002" integrator="Euler" cone="elliptic" impratio="10"/>

  <default>
    <default class="gen3">
      <joint axis="0 0 1" actuatorgravcomp="true"/>
      <site group="4" rgba="1 0.3 0.3 1" size="0.005"/>
      <!-- Armature 0.2 kg m^2 (reflected rotor inertia, an estimate): keeps the explicit servo damping of the
           Euler integrator stable (with 0.1 on J1-J4, dt M^-1 kv reaches 1.99). See README.md, "Grasp
           dynamics". -->
      <default class="large_joint">
        <joint armature="0.2" damping="1.0" frictionloss="0.2" actuatorfrcrange="-39 39"/>
        <position kp="2000" kv="100" forcerange="-39 39"/>
      </default>
      <default class="small_joint">
        <joint armature="0.2" damping="0.5" frictionloss="0.1" actuatorfrcrange="-9 9"/>
        <position kp="500" kv="25" forcerange="-9 9"/>
      </default>
      <default class="visual">
        <geom group="2" contype="0" conaffinity="0" density="0" rgba="0.78 0.78 0.80 1"/>
        <default class="ring">
          <geom rgba="0.15 0.15 0.17 1"/>
        </default>
      </default>
      <default class="collision">
        <geom group="3" density="0" rgba="0.5 0.5 0.9 0.4" friction="0.8 0.01 0.0001"/>
      </default>
      <default class="gripper">
        <!-- Finger armature 1.2 kg: the drive's reflected inertia. The 600 N s/m damping that sets the closing
             speed is integrated implicitly; against a 0.1 kg finger (dt 600 / m = 11) the pads ring on a fixed
             object, with 1.3 kg (0.9) they settle. -->
        <default class="finger">
          <joint type="slide" range="0 0.0425" armature="1.2" damping="600" frictionloss="0.5"/>
        </default>
        <default class="gripper_visual">
          <geom group="2" contype="0" conaffinity="0" density="0" rgba="0.12 0.12 0.13 1"/>
        </default>
        <!-- priority 1: the pad's contact parameters govern its contacts (no averaging with the object's
             solref). solref -62500 -825: stiffness as timeconst 4 ms, damping 825 1/s = 1.65 / timestep, the
             only term of the friction rows (slip speed = unmodelled relative acceleration / damping); 900 lets
             the skill library's grasped bottle slip out. -->
        <default class="pad">
          <geom type="box" group="3" density="0" size="0.004 0.011 0.019" friction="1.2 0.01 0.0002"
                condim="4" priority="1" solref="-62500 -825" solimp="0.95 0.99 0.001" rgba="0.05 0.05 0.05 1"/>
        </default>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="gen3_base" childclass="gen3" gravcomp="1">
      <inertial pos="-0.000648 -0.000166 0.084487" mass="1.697"
                fullinertia="0.004622 0.004495 0.002079 9e-06 6e-05 9e-06"/>
      <geom class="visual" type="cylinder" size="0.05 0.075" pos="0 0 0.075"/>
      <geom class="ring" type="cylinder" size="0.0505 0.006" pos="0 0 0.15"/>
      <geom class="collision" type="cylinder" size="0.05 0.075" pos="0 0 0.075"/>

      <body name="shoulder_link" pos="0 0 0.15643" quat="0 1 0 0" gravcomp="1">
        <inertial pos="-2.3e-05 -0.010364 -0.07336" mass="1.3773"
                  fullinertia="0.00457 0.004831 0.001409 1e-06 2e-06 0.000448"/>
        <joint name="joint_1" class="large_joint" limited="false" range="-6.2832 6.2832"/>
        <geom class="visual" type="capsule" size="0.045" fromto="0 0 -0.01 0 0.005375 -0.12838"/>
        <geom class="ring" type="cylinder" size="0.046 0.045" pos="0 0.005375 -0.12838" quat="1 1 0 0"/>
        <geom class="collision" type="capsule" size="0.045" fromto="0 0 -0.01 0 0.005375 -0.12838"/>

        <body name="half_arm_1_link" pos="0 0.005375 -0.12838" quat="1 1 0 0" gravcomp="1">
          <inertial pos="-4.4e-05 -0.09958 -0.013278" mass="1.1636"
                    fullinertia="0.011088 0.001072 0.011255 5e-06 0 -0.000691"/>
          <joint name="joint_2" class="large_joint" range="-2.41 2.41"/>
          <geom class="visual" type="capsule" size="0.045" fromto="0 -0.01 0 0 -0.21038 -0.006375"/>
          <geom class="collision" type="capsule" size="0.045" fromto="0 -0.01 0 0 -0.21038 -0.006375"/>

          <body name="half_arm_2_link" pos="0 -0.21038 -0.006375" quat="1 -1 0 0" gravcomp="1">
            <inertial pos="-4.4e-05 -0.006641 -0.117892" mass="1.1636"
                      fullinertia="0.010932 0.011127 0.001043 0 -7e-06 0.000606"/>
            <joint name="joint_3" class="large_joint" limited="false" range="-6.2832 6.2832"/>
            <geom class="visual" type="capsule" size="0.045" fromto="0 0 -0.01 0 0.006375 -0.21038"/>
            <geom class="ring" type="cylinder" size="0.046 0.045" pos="0 0.006375 -0.21038" quat="1 1 0 0"/>
            <geom class="collision" type="capsule" size="0.045" fromto="0 0 -0.01 0 0.006375 -0.21038"/>

            <body name="forearm_link" pos="0 0.006375 -0.21038" quat="1 1 0 0" gravcomp="1">
              <inertial pos="-1.8e-05 -0.075478 -0.015006" mass="0.9302"
                        fullinertia="0.008147 0.000631 0.008316 -1e-06 0 -0.0005"/>
              <joint name="joint_4" class="large_joint" range="-2.66 2.66"/>
              <geom class="visual" type="capsule" size="0.04" fromto="0 -0.01 0 0 -0.20843 -0.006375"/>
              <geom class="collision" type="capsule" size="0.04" fromto="0 -0.01 0 0 -0.20843 -0.006375"/>

              <body name="spherical_wrist_1_link" pos="0 -0.20843 -0.006375" quat="1 -1 0 0" gravcomp="1">
                <inertial pos="1e-06 -0.009432 -0.063883" mass="0.6781"
                          fullinertia="0.001596 0.001607 0.000399 0 0 0.000256"/>
                <joint name="joint_5" class="small_joint" limited="false" range="-6.2832 6.2832"/>
                <geom class="visual" type="capsule" size="0.035" fromto="0 0 -0.01 0 0.00017505 -0.10593"/>
                <geom class="ring" type="cylinder" size="0.036 0.035" pos="0 0.00017505 -0.10593"
                      quat="1 1 0 0"/>
                <geom class="collision" type="capsule" size="0.035" fromto="0 0 -0.01 0 0.00017505 -0.10593"/>

                <body name="spherical_wrist_2_link" pos="0 0.00017505 -0.10593" quat="1 1 0 0" gravcomp="1">
                  <inertial pos="1e-06 -0.045483 -0.00965" mass="0.6781"
                            fullinertia="0.001641 0.00041 0.001641 0 0 -0.000278"/>
                  <joint name="joint_6" class="small_joint" range="-2.23 2.23"/>
                  <geom class="visual" type="capsule" size="0.035" fromto="0 -0.01 0 0 -0.10593 -0.00017505"/>
                  <geom class="collision" type="capsule" size="0.035"
                        fromto="0 -0.01 0 0 -0.10593 -0.00017505"/>

                  <body name="bracelet_link" pos="0 -0.10593 -0.00017505" quat="1 -1 0 0" gravcomp="1">
                    <inertial pos="-0.000281 -0.011402 -0.029798" mass="0.5006"
                              fullinertia="0.000587 0.000369 0.000609 3e-06 3e-06 0.000118"/>
                    <joint name="joint_7" class="small_joint" limited="false" range="-6.2832 6.2832"/>
                    <geom class="visual" type="cylinder" size="0.037 0.028" pos="0 0 -0.033"/>
                    <geom class="ring" type="box" size="0.022 0.016 0.012" pos="0 -0.045 -0.05"/>
                    <geom class="collision" type="capsule" size="0.038" fromto="0 0 -0.01 0 0 -0.05"/>
                    <geom class="collision" type="box" size="0.022 0.016 0.012" pos="0 -0.045 -0.05"/>
                    <!-- Tool interface frame (kortex end_effector_link): z out of the tool. -->
                    <site name="flange" pos="0 0 -0.061525" quat="0 1 0 0"/>
                    <!-- Color camera of the vision module (kortex camera_color_frame), looking along the tool
                         axis; image up points away from the tool axis. -->
                    <camera name="wrist" pos="0 -0.05639 -0.058475" quat="0 0 0 1" fovy="42"
                            resolution="640 480"/>

                    <body name="gripper_base" pos="0 0 -0.061525" quat="0 1 0 0" childclass="gripper"
                          gravcomp="1">
                      <inertial pos="0 0 0.045" mass="0.725" diaginertia="0.0011 0.0010 0.0007"/>
                      <geom class="gripper_visual" type="cylinder" size="0.038 0.0075" pos="0 0 0.0075"/>
                      <geom class="gripper_visual" type="box" size="0.045 0.03 0.03" pos="0 0 0.045"/>
                      <geom class="collision" type="cylinder" size="0.038 0.0075" pos="0 0 0.0075"/>
                      <geom class="collision" type="box" size="0.045 0.03 0.03" pos="0 0 0.045"/>
                      <!-- Tool centre point between the pads, 0.12 m out of the tool interface (0.181525 m
                           below the bracelet joint frame); z = approach direction. -->
                      <site name="pinch_site" pos="0 0 0.12" group="4" rgba="1 0.3 0.3 1" size="0.005"/>

                      <body name="left_finger_link" pos="0 0 0" gravcomp="1">
                        <inertial pos="0.055 0 0.105" mass="0.1" diaginertia="4e-05 4e-05 1e-05"/>
                        <joint name="left_finger" class="finger" axis="-1 0 0"/>
                        <geom class="gripper_visual" type="box" size="0.006 0.011 0.032" pos="0.0565 0 0.105"/>
                        <geom class="collision" type="box" size="0.006 0.011 0.032" pos="0.0565 0 0.105"/>
                        <geom name="left_pad" class="pad" pos="0.0465 0 0.12"/>
                      </body>
                      <body name="right_finger_link" pos="0 0 0" gravcomp="1">
                        <inertial pos="-0.055 0 0.105" mass="0.1" diaginertia="4e-05 4e-05 1e-05"/>
                        <joint name="right_finger" class="finger" axis="1 0 0"/>
                        <geom class="gripper_visual" type="box" size="0.006 0.011 0.032"
                              pos="-0.0565 0 0.105"/>
                        <geom class="collision" type="box" size="0.006 0.011 0.032" pos="-0.0565 0 0.105"/>
                        <geom name="right_pad" class="pad" pos="-0.0465 0 0.12"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="gen3_base" body2="shoulder_link"/>
    <exclude body1="shoulder_link" body2="half_arm_1_link"/>
    <exclude body1="half_arm_1_link" body2="half_arm_2_link"/>
    <exclude body1="half_arm_2_link" body2="forearm_link"/>
    <exclude body1="forearm_link" body2="spherical_wrist_1_link"/>
    <exclude body1="spherical_wrist_1_link" body2="spherical_wrist_2_link"/>
    <exclude body1="spherical_wrist_2_link" body2="bracelet_link"/>
    <exclude body1="bracelet_link" body2="gripper_base"/>
    <exclude body1="bracelet_link" body2="left_finger_link"/>
    <exclude body1="bracelet_link" body2="right_finger_link"/>
    <exclude body1="gripper_base" body2="left_finger_link"/>
    <exclude body1="gripper_base" body2="right_finger_link"/>
    <exclude body1="left_finger_link" body2="right_finger_link"/>
  </contact>

  <tendon>
    <!-- Mean closing travel of the two fingers (m): 0 = open, 0.0425 = closed. -->
    <fixed name="gripper_closure">
      <joint joint="left_finger" coef="0.5"/>
      <joint joint="right_finger" coef="0.5"/>
    </fixed>
  </tendon>

  <equality>
    <!-- The 2F-85 linkage moves both fingers together. -->
    <joint name="finger_coupling" joint1="right_finger" joint2="left_finger" polycoef="0 1 0 0 0"
           solref="0.005 1"/>
  </equality>

  <actuator>
    <position name="actuator_1" joint="joint_1" class="large_joint" ctrlrange="-6.2832 6.2832"/>
    <position name="actuator_2" joint="joint_2" class="large_joint" ctrlrange="-2.41 2.41"/>
    <position name="actuator_3" joint="joint_3" class="large_joint" ctrlrange="-6.2832 6.2832"/>
    <position name="actuator_4" joint="joint_4" class="large_joint" ctrlrange="-2.66 2.66"/>
    <position name="actuator_5" joint="joint_5" class="small_joint" ctrlrange="-6.2832 6.2832"/>
    <position name="actuator_6" joint="joint_6" class="small_joint" ctrlrange="-2.23 2.23"/>
    <position name="actuator_7" joint="joint_7" class="small_joint" ctrlrange="-6.2832 6.2832"/>
    <!-- force = kp (0.0425 ctrl - closure) - kv d(closure)/dt, kp = 20000 N/m, kv = 50 N s/m, |force| <= 100 N
         (50 N squeeze per pad). ctrl 0 = open (85 mm), 1 = closed. -->
    <general name="gripper" tendon="gripper_closure" ctrlrange="0 1" forcerange="-100 100"
             gainprm="850" biastype="affine" biasprm="0 -20000 -50"/>
  </actuator>

  <keyframe>
    <!-- ready: the project's own pose over the table, not Kortex's Home (which points the tool forward):
         pinch_site 0.497 m in front of the base, 0.301 m above it, tool pointing down. -->
    <key name="ready" qpos="0 0.47 3.1416 -1.33 0 -1.34 1.5708 0 0" ctrl="0 0.47 3.1416 -1.33 0 -1.34 1.5708 0"/>
    <!-- retract: the Kortex "Retract" pose (0, 340, 180, 214, 0, 310, 90 deg). -->
    <key name="retract" qpos="0 -0.35 3.14 -2.54 0 -0.87 1.57 0 0" ctrl="0 -0.35 3.14 -2.54 0 -0.87 1.57 0"/>
  </keyframe>
</mujoco>
