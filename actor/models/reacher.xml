<!-- rcac: two-link planar reacher (DMC reacher_easy / reacher_hard), written from dmc-tasks.md §2.1.
     Element order fixes body/geom/camera ids that the task code and the tests rely on: do not reorder. -->
<mujoco model="two-link planar reacher">
  <include file="./common/skybox.xml"/>
  <include file="./common/visual.xml"/>
  <include file="./common/materials.xml"/>

  <option timestep="0.02">
    <flag contact="disable"/>
  </option>

  <default>
    <motor ctrllimited="true" ctrlrange="-1 1" gear="0.05"/>
    <joint type="hinge" axis="0 0 1" damping="0.01"/>
  </default>

  <worldbody>
    <light name="light" pos="0 0 1"/>
    <camera name="fixed" pos="0 0 0.75" quat="1 0 0 0"/>

    <!-- arena: floor and four low walls -->
    <geom name="ground"     type="plane" material="grid"       pos="0 0 0"       size="0.3 0.3 10"/>
    <geom name="wall_x"     type="plane" material="decoration" pos="-0.3 0 0.02" size="0.02 0.3 0.02" zaxis="1 0 0"/>
    <geom name="wall_y"     type="plane" material="decoration" pos="0 -0.3 0.02" size="0.3 0.02 0.02" zaxis="0 1 0"/>
    <geom name="wall_neg_x" type="plane" material="decoration" pos="0.3 0 0.02"  size="0.02 0.3 0.02" zaxis="-1 0 0"/>
    <geom name="wall_neg_y" type="plane" material="decoration" pos="0 0.3 0.02"  size="0.3 0.02 0.02" zaxis="0 -1 0"/>

    <!-- the arm: shoulder post, upper arm, hand, fingertip -->
    <geom name="root" type="cylinder" material="decoration" size="0.011" fromto="0 0 0  0 0 0.02"/>
    <body name="arm" pos="0 0 0.01">
      <geom name="arm" type="capsule" material="self" size="0.01" fromto="0 0 0  0.12 0 0"/>
      <joint name="shoulder"/>
      <body name="hand" pos="0.12 0 0">
        <geom name="hand" type="capsule" material="self" size="0.01" fromto="0 0 0  0.1 0 0"/>
        <joint name="wrist" limited="true" range="-160 160"/>
        <body name="finger" pos="0.12 0 0">
          <camera name="hand" mode="track" pos="0 0 0.2"/>
          <geom name="finger" type="sphere" material="effector" size="0.01"/>
        </body>
      </body>
    </body>

    <!-- target: the task moves and resizes it every episode -->
    <geom name="target" type="sphere" material="target" size="0.05" pos="0 0 0.01"/>
  </worldbody>

  <actuator>
    <motor name="shoulder" joint="shoulder"/>
    <motor name="wrist" joint="wrist"/>
  </actuator>
</mujoco>
