<!--
  KUKA LBR4+ (LWR 4+) 7-DoF arm, written for grasp-type-bench from public kinematic facts
  (kuka-isir/rtt_lwr lwr_description URDF, CeCILL-C; joint offsets, axes, limits, masses, damping and
  friction in docs/robot.md). Collision: capsules and cylinders only (primitives), visible in group 1.
  Inertias: from the capsule geoms at the URDF link masses.
  Actuation (docs/robot.md): position servos with force limits at the LBR4+ joint torque ratings
  (176/176/100/100/100/38/38 N m), kp chosen so a 1 kg payload 0.8 m out sags < 3 mm, critically
  damped (dampratio 1). Gravity of the arm and hand is compensated through the actuators
  (gravcomp + actuatorgravcomp), as the real KUKA controller does; it counts against the force limits.
  The hand attaches at site "lbr4_flange" (see grasp_type_bench/sim/mount.py).
-->
<mujoco model="lbr4">
  <compiler angle="degree" autolimits="true"/>
  <default>
    <default class="lbr4">
      <joint armature="0.1"/>
      <geom type="capsule" group="1" contype="2" conaffinity="1" rgba="0.95 0.5 0.1 1" condim="3" friction="1 0.005 0.0001"/>
      <position dampratio="1"/>
      <default class="lbr4_odd">
        <joint axis="0 0 1" range="-170 170"/>
        <position ctrlrange="-170 170"/>
      </default>
      <default class="lbr4_even">
        <joint range="-120 120"/>
        <position ctrlrange="-120 120"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="link0" childclass="lbr4" gravcomp="1">
      <geom name="link0_col" type="cylinder" size="0.08 0.051" pos="0 0 0.051" mass="1.2103" rgba="0.5 0.5 0.5 1"/>
      <body name="link1" pos="0 0 0.102" gravcomp="1">
        <joint name="j0" class="lbr4_odd" damping="0.2" frictionloss="1.0" actuatorgravcomp="true"/>
        <geom name="link1_col" size="0.06" fromto="0 0 0.0 0 0 0.2085" mass="2.3034"/>
        <body name="link2" pos="0 0 0.2085" gravcomp="1">
          <joint name="j1" class="lbr4_even" axis="0 -1 0" damping="0.18" frictionloss="1.0" actuatorgravcomp="true"/>
          <geom name="link2_col" size="0.06" fromto="0 0 0.0 0 0 0.1915" mass="2.3034"/>
          <body name="link3" pos="0 0 0.1915" gravcomp="1">
            <joint name="j2" class="lbr4_odd" damping="0.1" frictionloss="1.0" actuatorgravcomp="true"/>
            <geom name="link3_col" size="0.06" fromto="0 0 0.0 0 0 0.2085" mass="2.3034"/>
            <body name="link4" pos="0 0 0.2085" gravcomp="1">
              <joint name="j3" class="lbr4_even" axis="0 1 0" damping="0.15" frictionloss="1.0" actuatorgravcomp="true"/>
              <geom name="link4_col" size="0.06" fromto="0 0 0.0 0 0 0.1915" mass="2.3034"/>
              <body name="link5" pos="0 0 0.1915" gravcomp="1">
                <joint name="j4" class="lbr4_odd" damping="0.12" frictionloss="0.4" actuatorgravcomp="true"/>
                <geom name="link5_col" size="0.055" fromto="0 0 0.0 0 0 0.1985" mass="1.6006"/>
                <body name="link6" pos="0 0 0.1985" gravcomp="1">
                  <joint name="j5" class="lbr4_even" axis="0 -1 0" damping="0.1" frictionloss="0.1" actuatorgravcomp="true"/>
                  <geom name="link6_col" type="sphere" size="0.06" mass="1.493"/>
                  <body name="link7" pos="0 0 0.078" gravcomp="1">
                    <joint name="j6" class="lbr4_odd" damping="0.1" frictionloss="0.1" actuatorgravcomp="true"/>
                    <geom name="link7_col" type="cylinder" size="0.04 0.01" pos="0 0 -0.01" mass="0.1087" rgba="0.5 0.5 0.5 1"/>
                    <site name="flange" size="0.01"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="j0" joint="j0" class="lbr4_odd" kp="3000" forcerange="-176 176"/>
    <position name="j1" joint="j1" class="lbr4_even" kp="3000" forcerange="-176 176"/>
    <position name="j2" joint="j2" class="lbr4_odd" kp="1500" forcerange="-100 100"/>
    <position name="j3" joint="j3" class="lbr4_even" kp="1500" forcerange="-100 100"/>
    <position name="j4" joint="j4" class="lbr4_odd" kp="800" forcerange="-100 100"/>
    <position name="j5" joint="j5" class="lbr4_even" kp="500" forcerange="-38 38"/>
    <position name="j6" joint="j6" class="lbr4_odd" kp="300" forcerange="-38 38"/>
  </actuator>
</mujoco>
