<!--
  The grasping scene of Lu & Hermans (2019), re-expressed in grasp-type-bench's world frame: z up,
  floor at z = 0, robot base at the origin facing +x. Table top at z = 0.59 m, 0.61 m deep (x) and
  0.9125 m wide (y) (paper simulation constants, docs/method.md §3). The robot stands on a pedestal;
  its height and the table's distance are chosen so the whole spawn region is reachable for top and
  side grasps (docs/robot.md). The robot, the object and the depth camera are added by
  grasp_type_bench/sim/scene.py with mujoco.MjSpec.
-->
<mujoco model="grasp_type_scene">
  <compiler angle="radian" autolimits="true"/>
  <statistic center="0.6 0 0.7" extent="1.5"/>
  <visual>
    <global offwidth="1280" offheight="960"/>
    <quality shadowsize="0"/>
    <map znear="0.01" zfar="8"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.25 0.28 0.3" rgb2="0.35 0.38 0.4" width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="8 8"/>
    <material name="table" rgba="0.62 0.5 0.38 1"/>
    <material name="pedestal" rgba="0.3 0.3 0.32 1"/>
  </asset>
  <worldbody>
    <light name="key" pos="1.2 -0.8 2.5" dir="-0.3 0.3 -1" directional="true" diffuse="0.7 0.7 0.7" castshadow="false"/>
    <light name="fill" pos="-0.5 0.8 2.5" dir="0.3 -0.3 -1" directional="true" diffuse="0.35 0.35 0.35" castshadow="false"/>
    <geom name="floor" type="plane" size="3 3 0.05" material="floor" contype="1" conaffinity="7"/>
    <body name="table" pos="0.65 0 0.295">
      <geom name="table_top" type="box" size="0.305 0.45625 0.295" material="table" contype="1" conaffinity="7" friction="1 0.005 0.0001" condim="3"/>
    </body>
    <body name="pedestal" pos="0 0 0.2">
      <geom name="pedestal" type="cylinder" size="0.12 0.2" material="pedestal" contype="1" conaffinity="7"/>
      <site name="robot_mount" pos="0 0 0.2" size="0.01"/>
    </body>
  </worldbody>
</mujoco>
