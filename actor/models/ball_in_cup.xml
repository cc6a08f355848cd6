<!-- rcac: a cup on two slide joints and a ball tied to it by a string (DMC ball_in_cup_catch),
     written from dmc-tasks.md §2.3. Element order fixes ids the task code relies on: do not reorder. -->
<mujoco model="ball in cup">
  <include file="./common/visual.xml"/>
  <include file="./common/skybox.xml"/>
  <include file="./common/materials.xml"/>

  <default>
    <motor gear="5" ctrllimited="true" ctrlrange="-1 1"/>
    <default class="cup">
      <geom type="capsule" material="self" size="0.008"/>
      <joint type="slide" stiffness="20" damping="3"/>
    </default>
  </default>

  <worldbody>
    <light name="light" directional="true" pos="0 0 2" diffuse="0.6 0.6 0.6" specular="0.3 0.3 0.3"/>
    <geom name="ground" type="plane" material="grid" pos="0 0 0" size="0.6 0.2 10"/>
    <camera name="cam0" pos="0 -1 0.8" xyaxes="1 0 0  0 1 2"/>
    <camera name="cam1" pos="0 -1 0.4" xyaxes="1 0 0  0 0 1"/>

    <!-- the cup: an open U of five capsules in the x-z plane -->
    <body name="cup" childclass="cup" pos="0 0 0.6">
      <joint name="cup_x" axis="1 0 0"/>
      <joint name="cup_z" axis="0 0 1"/>
      <geom name="cup_part_0" fromto="-0.05 0 0       -0.05 0 -0.075"/>
      <geom name="cup_part_1" fromto="-0.05 0 -0.075  -0.025 0 -0.1"/>
      <geom name="cup_part_2" fromto="-0.025 0 -0.1    0.025 0 -0.1"/>
      <geom name="cup_part_3" fromto="0.025 0 -0.1     0.05 0 -0.075"/>
      <geom name="cup_part_4" fromto="0.05 0 -0.075    0.05 0 0"/>
      <site name="cup" size="0.005" pos="0 0 -0.108"/>
      <site name="target" type="box" group="4" size="0.05 0.006 0.05" pos="0 0 -0.05"/>
    </body>

    <!-- the ball, free to move in x and z -->
    <body name="ball" pos="0 0 0.2">
      <joint name="ball_x" type="slide" axis="1 0 0"/>
      <joint name="ball_z" type="slide" axis="0 0 1"/>
      <geom name="ball" type="sphere" material="effector" size="0.025"/>
      <site name="ball" size="0.005"/>
    </body>
  </worldbody>

  <actuator>
    <motor name="x" joint="cup_x"/>
    <motor name="z" joint="cup_z"/>
  </actuator>

  <tendon>
    <spatial name="string" width="0.003" limited="true" range="0 0.3">
      <site site="ball"/>
      <site site="cup"/>
    </spatial>
  </tendon>
</mujoco>
