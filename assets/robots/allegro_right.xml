<!--
  Allegro Hand v4, right hand, written for grasp-type-bench from public kinematic facts
  (simlabrobotics/allegro_hand_ros and Wonikrobotics-git/allegro_hand_ros_v4 URDFs, BSD; see
  docs/robot.md). Frame of body "palm" = URDF palm_link: +x out of the palm's inner face (fingers flex
  toward +x), +y toward the index finger, +z toward the fingertips. Collision: primitives only.
  Masses: Wonik v4 URDF; inertias from the collision boxes at those masses.
  Actuation (see docs/robot.md): position servos, kp 3 N m/rad, force limit +-0.7 N m (the real
  Allegro's joint torque), joint damping 0.1 N m s/rad, armature 0.001 kg m^2 (reflected motor inertia,
  also keeps the light distal links stable at dt = 2 ms).
-->
<mujoco model="allegro_right">
  <compiler angle="radian" eulerseq="XYZ" autolimits="true"/>
  <default>
    <default class="allegro">
      <joint axis="0 1 0" damping="0.1" armature="0.001"/>
      <position kp="3" forcerange="-0.7 0.7"/>
      <geom rgba="0.15 0.15 0.15 1"/>
      <default class="hand_col">
        <geom type="box" group="1" contype="4" conaffinity="5" condim="4" friction="1 0.005 0.0001"/>
      </default>
      <default class="hand_tip">
        <geom type="sphere" size="0.012" group="1" contype="4" conaffinity="5" condim="4" friction="1 0.005 0.0001" rgba="0.9 0.9 0.9 1"/>
      </default>
      <default class="finger_j0">
        <joint axis="0 0 1" range="-0.47 0.47"/>
        <position ctrlrange="-0.47 0.47"/>
      </default>
      <default class="finger_j1">
        <joint range="-0.196 1.61"/>
        <position ctrlrange="-0.196 1.61"/>
      </default>
      <default class="finger_j2">
        <joint range="-0.174 1.709"/>
        <position ctrlrange="-0.174 1.709"/>
      </default>
      <default class="finger_j3">
        <joint range="-0.227 1.618"/>
        <position ctrlrange="-0.227 1.618"/>
      </default>
      <default class="thumb_j0">
        <joint axis="-1 0 0" range="0.263 1.396"/>
        <position ctrlrange="0.263 1.396"/>
      </default>
      <default class="thumb_j1">
        <joint axis="0 0 1" range="-0.105 1.163"/>
        <position ctrlrange="-0.105 1.163"/>
      </default>
      <default class="thumb_j2">
        <joint range="-0.189 1.644"/>
        <position ctrlrange="-0.189 1.644"/>
      </default>
      <default class="thumb_j3">
        <joint range="-0.162 1.719"/>
        <position ctrlrange="-0.162 1.719"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="palm" childclass="allegro">
      <geom name="palm_col" class="hand_col" size="0.0204 0.0565 0.0475" pos="-0.0093 0 -0.0475" mass="0.4154"/>
      <!-- grasp frame: palm_link axes, origin at the centre of the palm's inner face (x = -0.0093 + 0.0204) -->
      <site name="palm_grasp" pos="0.0111 0 -0.0475" size="0.005"/>
      <!-- index: joint_0..3 origins, axes and limits from the Allegro v4 URDF (allegro_facts.json) -->
      <body name="index_link0" pos="0 0.0435 -0.001542" euler="-0.08726646255 0 0">
        <joint name="index_j0" class="finger_j0"/>
        <geom name="index_link0_col" class="hand_col" size="0.0098 0.01375 0.0082" pos="0 0 0.0082" mass="0.0119"/>
        <body name="index_link1" pos="0 0 0.0164">
          <joint name="index_j1" class="finger_j1"/>
          <geom name="index_link1_col" class="hand_col" size="0.0098 0.01375 0.027" pos="0 0 0.027" mass="0.065"/>
          <body name="index_link2" pos="0 0 0.054">
            <joint name="index_j2" class="finger_j2"/>
            <geom name="index_link2_col" class="hand_col" size="0.0098 0.01375 0.0192" pos="0 0 0.0192" mass="0.0355"/>
            <body name="index_link3" pos="0 0 0.0384">
              <joint name="index_j3" class="finger_j3"/>
              <geom name="index_link3_col" class="hand_col" size="0.0098 0.01375 0.01335" pos="0 0 0.01335" mass="0.0096"/>
              <geom name="index_tip" class="hand_tip" pos="0 0 0.0267" mass="0.0168"/>
              <site name="index_tip" pos="0 0 0.0267" size="0.004"/>
            </body>
          </body>
        </body>
      </body>
      <!-- middle: joint_0..3 origins, axes and limits from the Allegro v4 URDF (allegro_facts.json) -->
      <body name="middle_link0" pos="0 0 0.0007" euler="0 0 0">
        <joint name="middle_j0" class="finger_j0"/>
        <geom name="middle_link0_col" class="hand_col" size="0.0098 0.01375 0.0082" pos="0 0 0.0082" mass="0.0119"/>
        <body name="middle_link1" pos="0 0 0.0164">
          <joint name="middle_j1" class="finger_j1"/>
          <geom name="middle_link1_col" class="hand_col" size="0.0098 0.01375 0.027" pos="0 0 0.027" mass="0.065"/>
          <body name="middle_link2" pos="0 0 0.054">
            <joint name="middle_j2" class="finger_j2"/>
            <geom name="middle_link2_col" class="hand_col" size="0.0098 0.01375 0.0192" pos="0 0 0.0192" mass="0.0355"/>
            <body name="middle_link3" pos="0 0 0.0384">
              <joint name="middle_j3" class="finger_j3"/>
              <geom name="middle_link3_col" class="hand_col" size="0.0098 0.01375 0.01335" pos="0 0 0.01335" mass="0.0096"/>
              <geom name="middle_tip" class="hand_tip" pos="0 0 0.0267" mass="0.0168"/>
              <site name="middle_tip" pos="0 0 0.0267" size="0.004"/>
            </body>
          </body>
        </body>
      </body>
      <!-- ring: joint_0..3 origins, axes and limits from the Allegro v4 URDF (allegro_facts.json) -->
      <body name="ring_link0" pos="0 -0.0435 -0.001542" euler="0.08726646255 0 0">
        <joint name="ring_j0" class="finger_j0"/>
        <geom name="ring_link0_col" class="hand_col" size="0.0098 0.01375 0.0082" pos="0 0 0.0082" mass="0.0119"/>
        <body name="ring_link1" pos="0 0 0.0164">
          <joint name="ring_j1" class="finger_j1"/>
          <geom name="ring_link1_col" class="hand_col" size="0.0098 0.01375 0.027" pos="0 0 0.027" mass="0.065"/>
          <body name="ring_link2" pos="0 0 0.054">
            <joint name="ring_j2" class="finger_j2"/>
            <geom name="ring_link2_col" class="hand_col" size="0.0098 0.01375 0.0192" pos="0 0 0.0192" mass="0.0355"/>
            <body name="ring_link3" pos="0 0 0.0384">
              <joint name="ring_j3" class="finger_j3"/>
              <geom name="ring_link3_col" class="hand_col" size="0.0098 0.01375 0.01335" pos="0 0 0.01335" mass="0.0096"/>
              <geom name="ring_tip" class="hand_tip" pos="0 0 0.0267" mass="0.0168"/>
              <site name="ring_tip" pos="0 0 0.0267" size="0.004"/>
            </body>
          </body>
        </body>
      </body>
      <!-- thumb: joint_12..15 from the Allegro v4 URDF; link12 box from the URDF collision origin -->
      <body name="thumb_link0" pos="-0.0182 0.019333 -0.045987" euler="0 -1.65806278845 -1.5707963259">
        <joint name="thumb_j0" class="thumb_j0"/>
        <geom name="thumb_link0_col" class="hand_col" size="0.0179 0.017 0.02275" pos="-0.0179 0.009 0.0145" mass="0.0176"/>
        <body name="thumb_link1" pos="-0.027 0.005 0.0399">
          <joint name="thumb_j1" class="thumb_j1"/>
          <geom name="thumb_link1_col" class="hand_col" size="0.0098 0.01375 0.00885" pos="0 0 0.00885" mass="0.0119"/>
          <body name="thumb_link2" pos="0 0 0.0177">
            <joint name="thumb_j2" class="thumb_j2"/>
            <geom name="thumb_link2_col" class="hand_col" size="0.0098 0.01375 0.0257" pos="0 0 0.0257" mass="0.038"/>
            <body name="thumb_link3" pos="0 0 0.0514">
              <joint name="thumb_j3" class="thumb_j3"/>
              <geom name="thumb_link3_col" class="hand_col" size="0.0098 0.01375 0.02115" pos="0 0 0.02115" mass="0.0388"/>
              <geom name="thumb_tip" class="hand_tip" pos="0 0 0.0423" mass="0.0168"/>
              <site name="thumb_tip" pos="0 0 0.0423" size="0.004"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude body1="palm" body2="index_link1"/>
    <exclude body1="palm" body2="middle_link1"/>
    <exclude body1="palm" body2="ring_link1"/>
    <exclude body1="palm" body2="thumb_link1"/>
    <exclude body1="palm" body2="thumb_link2"/>
    <exclude body1="thumb_link0" body2="thumb_link2"/>
  </contact>

  <actuator>
    <position name="index_j0" joint="index_j0" class="finger_j0"/>
    <position name="index_j1" joint="index_j1" class="finger_j1"/>
    <position name="index_j2" joint="index_j2" class="finger_j2"/>
    <position name="index_j3" joint="index_j3" class="finger_j3"/>
    <position name="middle_j0" joint="middle_j0" class="finger_j0"/>
    <position name="middle_j1" joint="middle_j1" class="finger_j1"/>
    <position name="middle_j2" joint="middle_j2" class="finger_j2"/>
    <position name="middle_j3" joint="middle_j3" class="finger_j3"/>
    <position name="ring_j0" joint="ring_j0" class="finger_j0"/>
    <position name="ring_j1" joint="ring_j1" class="finger_j1"/>
    <position name="ring_j2" joint="ring_j2" class="finger_j2"/>
    <position name="ring_j3" joint="ring_j3" class="finger_j3"/>
    <position name="thumb_j0" joint="thumb_j0" class="thumb_j0"/>
    <position name="thumb_j1" joint="thumb_j1" class="thumb_j1"/>
    <position name="thumb_j2" joint="thumb_j2" class="thumb_j2"/>
    <position name="thumb_j3" joint="thumb_j3" class="thumb_j3"/>
  </actuator>
</mujoco>
