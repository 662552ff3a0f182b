<!--
  Tasrobot0, the five-axis teach-and-replay arm of R. H. Y. Lam (1987).

  Joints: body (vertical, 270 deg), shoulder and elbow (horizontal, 90 deg each), wrist pitch
  and roll (differential of two stepper shafts), two spring-closed gripper jaws opened by a
  steel string from a spool in the body link. Units: SI, angles in degrees in this file
  (compiled to radians). Every number is derived in models/README.md.
-->
<mujoco model="tasrobot0">
  <compiler angle="degree" autolimits="true"/>

  <option timestep="0.001" integrator="implicitfast"/>

  <custom>
    <!-- twin constants with no native MJCF attribute (models/README.md) -->
    <!-- pot voltage over a DC joint's full range, V (Table 5.4-1); +-10 V about mid-range -->
    <numeric name="pot_span_v" data="20"/>
    <!-- gripper-motor pot: 0 V at the spool's closed stop, this many V at its far stop -->
    <numeric name="gripper_pot_span_v" data="10"/>
    <!-- wrist output per stepper step, rad (0.6 deg; section 2.3, section 7.2a) -->
    <numeric name="wrist_step_rad" data="0.010471975511965976"/>
    <!-- string tension above which the gripper or arm is damaged, N (section 2.1c) -->
    <numeric name="string_damage_tension_n" data="80"/>
    <!-- position-dependent static friction (twin-side addition 3 in twin/arm.py): a tight
         spot at centre (rad), static level peak (N m, motor side) within halfwidth (rad),
         falling to the dcmotor's lugre static level over flank (rad); the Coulomb level
         follows in proportion; tasrobot calibrate writes them (models/README.md) -->
    <numeric name="static_profile_body" data="-0.471239 0.0942478 0.188496 0.00816519"/>
    <numeric name="static_profile_shoulder" data="-0.15708 0.0314159 0.0628319 0.0104744"/>
    <numeric name="static_profile_elbow" data="-0.15708 0.0314159 0.0628319 0.0323647"/>
  </custom>

  <default>
    <default class="tasrobot0">
      <geom contype="0" conaffinity="0" group="2" material="aluminium"/>
      <site group="4" size="0.003"/>
      <default class="dc_joint">
        <joint type="hinge" limited="true" solreflimit="0.004 1"/>
      </default>
      <default class="wrist">
        <joint type="hinge" limited="true" damping="0.002" solreflimit="0.004 1"/>
        <default class="stepper">
          <!-- a stepper shaft held at its step target; output units (rad of output) -->
          <position kp="30" dampratio="1" forcerange="-0.5 0.5"/>
        </default>
      </default>
      <default class="jaw">
        <!-- compression spring closing the jaw (preloaded against the closed stop) -->
        <joint type="hinge" range="0 40" stiffness="0.075" springref="-30" damping="0.0005"
               armature="1e-5" solreflimit="0.004 1"/>
        <geom material="steel"/>
      </default>
      <default class="visual_dark">
        <geom material="dark"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="aluminium" rgba="0.75 0.77 0.80 1"/>
    <material name="dark" rgba="0.18 0.18 0.20 1"/>
    <material name="steel" rgba="0.55 0.57 0.60 1"/>
    <material name="orange" rgba="0.90 0.45 0.10 1"/>
  </asset>

  <worldbody>
    <body name="base" childclass="tasrobot0">
      <geom name="base" type="cylinder" size="0.08 0.025" pos="0 0 0.025" mass="3"
            class="visual_dark"/>
      <body name="body_link" pos="0 0 0.05">
        <joint name="body" class="dc_joint" axis="0 0 1" range="-135 135"/>
        <geom name="body_column" type="cylinder" size="0.035 0.07" pos="0 0 0.07" mass="0.5"/>
        <geom name="body_yoke" type="box" size="0.03 0.045 0.015" pos="0 0 0.145" mass="0.1"/>
        <geom name="gripper_motor" type="cylinder" size="0.015 0.03" pos="-0.05 0 0.05"
              mass="0.15" class="visual_dark"/>
        <site name="string_guide_body" pos="-0.012 0 0.12"/>
        <!-- string pulleys on the shoulder axis: a constant moment arm (wrap + sidesite) -->
        <geom name="shoulder_pulley" type="cylinder" size="0.012 0.006" pos="0 0 0.16"
              euler="90 0 0" mass="0.002" class="visual_dark"/>
        <site name="shoulder_side" pos="-0.012 0 0.175"/>
        <body name="spool" pos="-0.012 0 0.03">
          <joint name="spool" type="slide" axis="0 0 -1" range="0 0.07" damping="1"
                 solreflimit="0.004 1"/>
          <geom name="spool" type="cylinder" size="0.008 0.006" euler="90 0 0" mass="0.02"
                material="orange"/>
          <site name="string_spool"/>
        </body>
        <body name="upper_arm" pos="0 0 0.16" euler="0 -45 0">
          <joint name="shoulder" class="dc_joint" axis="0 -1 0" range="-45 45"/>
          <geom name="upper_arm" type="box" size="0.125 0.02 0.012" pos="0.125 0 0" mass="0.35"/>
          <geom name="shoulder_hub" type="cylinder" size="0.025 0.03" euler="90 0 0"
                mass="0.05" class="visual_dark"/>
          <site name="string_shoulder" pos="0.03 0 0.012"/>
          <site name="string_upper_arm" pos="0.22 0 0.012"/>
          <geom name="elbow_pulley" type="cylinder" size="0.012 0.006" pos="0.25 0 0"
                euler="90 0 0" mass="0.002" class="visual_dark"/>
          <site name="elbow_side" pos="0.25 0 0.02"/>
          <body name="forearm" pos="0.25 0 0" euler="0 45 0">
            <joint name="elbow" class="dc_joint" axis="0 -1 0" range="-45 45"/>
            <geom name="forearm" type="box" size="0.1 0.016 0.01" pos="0.1 0 0" mass="0.2"/>
            <geom name="elbow_hub" type="cylinder" size="0.02 0.025" euler="90 0 0"
                  mass="0.04" class="visual_dark"/>
            <site name="string_elbow" pos="0.03 0 0.012"/>
            <site name="string_forearm" pos="0.19 0 0.013"/>
            <body name="wrist_pitch" pos="0.2 0 0">
              <joint name="pitch" class="wrist" axis="0 -1 0" range="0 145.2" ref="72.6"/>
              <geom name="wrist_housing" type="box" size="0.015 0.022 0.015" pos="0.01 0 0"
                    mass="0.06" class="visual_dark"/>
              <site name="string_pitch" pos="0.02 0 0"/>
              <body name="wrist_roll" pos="0.03 0 0">
                <joint name="roll" class="wrist" axis="1 0 0" range="0 270" ref="135"/>
                <geom name="palm" type="box" size="0.008 0.022 0.025" pos="0.008 0 0"
                      mass="0.04"/>
                <site name="string_palm" pos="0.01 0 0.022"/>
                <site name="grip_centre" pos="0.065 0 0"/>
                <body name="jaw_left" pos="0.045 0 0.012">
                  <joint name="jaw_left" class="jaw" axis="0 -1 0"/>
                  <geom name="jaw_left" type="box" size="0.02 0.01 0.003" pos="0.02 0 0"
                        mass="0.01"/>
                  <site name="string_jaw" pos="0 0 0.01"/>
                </body>
                <body name="jaw_right" pos="0.045 0 -0.012">
                  <joint name="jaw_right" class="jaw" axis="0 1 0"/>
                  <geom name="jaw_right" type="box" size="0.02 0.01 0.003" pos="0.02 0 0"
                        mass="0.01"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <!-- the wrist differential: the two stepper shafts in output units -->
    <fixed name="shaft_a" armature="0.0002">
      <joint joint="pitch" coef="1"/>
      <joint joint="roll" coef="1"/>
    </fixed>
    <fixed name="shaft_b" armature="0.0002">
      <joint joint="pitch" coef="1"/>
      <joint joint="roll" coef="-1"/>
    </fixed>
    <!-- the steel string: taut only at its length (range upper limit), never a spring -->
    <spatial name="string" range="0 0.7098" solreflimit="0.002 1" width="0.0008"
             rgba="0.9 0.9 0.9 1">
      <site site="string_spool"/>
      <site site="string_guide_body"/>
      <geom geom="shoulder_pulley" sidesite="shoulder_side"/>
      <site site="string_shoulder"/>
      <site site="string_upper_arm"/>
      <geom geom="elbow_pulley" sidesite="elbow_side"/>
      <site site="string_elbow"/>
      <site site="string_forearm"/>
      <site site="string_pitch"/>
      <site site="string_palm"/>
      <site site="string_jaw"/>
    </spatial>
  </tendon>

  <equality>
    <!-- the two jaws are geared together (two-bar linkages on one yoke) -->
    <joint name="jaws" joint1="jaw_right" joint2="jaw_left" polycoef="0 1 0 0 0"
           solref="0.002 1"/>
    <!-- the self-locking gripper gear: engaged by the twin while the gripper motor is off -->
    <joint name="spool_lock" joint1="spool" polycoef="0 0 0 0 0" solref="0.002 1"/>
  </equality>

  <actuator>
    <dcmotor name="body" ctrlrange="-12.8 12.8" joint="body" gear="500" resistance="20"
             motorconst="0.0398368 0.0398368" inductance="0.310888 0"
             armature="6.59131e-06" damping="6.76006e-06"
             lugre="0.111543 0.000217088 0.00139429 0.00278858 10"/>
    <dcmotor name="shoulder" ctrlrange="-12.8 12.8" joint="shoulder" gear="400" resistance="29.0275"
             motorconst="0.0393968 0.0393968" inductance="0.520816 0"
             armature="3.73867e-06" damping="4.09045e-06"
             lugre="0.125543 0.000179152 0.00125543 0.00251086 8"/>
    <dcmotor name="elbow" ctrlrange="-12.8 12.8" joint="elbow" gear="300" resistance="8.14595"
             motorconst="0.034087 0.034087" inductance="0.0819079 0"
             armature="1.74929e-05" damping="1.75968e-05"
             lugre="0.709299 0.000883226 0.00531974 0.0106395 6"/>
    <dcmotor name="gripper" joint="spool" gear="20000" resistance="72"
             motorconst="0.015 0.015" armature="2e-8" ctrlrange="-12 12"/>
    <position name="stepper_a" class="stepper" tendon="shaft_a"/>
    <position name="stepper_b" class="stepper" tendon="shaft_b"/>
  </actuator>

  <keyframe>
    <!-- qpos: body spool shoulder elbow pitch roll jaw_left jaw_right (rad, m);
         ctrl: body shoulder elbow gripper (V), stepper_a = pitch+roll, stepper_b = pitch-roll (rad) -->
    <!-- home: DC joints at mid-range, wrist straight (pitch 121, roll 225 steps from code 0) -->
    <key name="home" qpos="0 0 0 0 1.2671090369478 2.3561944901923 0 0"
         ctrl="0 0 0 0 3.6233035271401 -1.0890854532445"/>
    <!-- wrist_reference: the ALIGN reference (pitch code 100, roll code 150; Table 7.2a-1) -->
    <key name="wrist_reference" qpos="0 0 0 0 1.0471975511966 1.5707963267949 0 0"
         ctrl="0 0 0 0 2.6179938779915 -0.5235987755983"/>
  </keyframe>

  <sensor>
    <jointpos name="jaw_opening" joint="jaw_left"/>
    <tendonlimitfrc name="string_tension" tendon="string"/>
    <tendonpos name="string_length" tendon="string"/>
  </sensor>
</mujoco>
