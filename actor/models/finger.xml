<!-- rcac: a two-link finger and a free spinner (DMC finger_spin / finger_turn_*), written from
     dmc-tasks.md §2.4. Element and sensor order fix ids and sensordata addresses: do not reorder. -->
<mujoco model="finger">
  <include file="./common/visual.xml"/>
  <include file="./common/skybox.xml"/>
  <include file="./common/materials.xml"/>

  <option timestep="0.01" iterations="200" cone="elliptic">
    <flag gravity="disable"/>
  </option>

  <default>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
    <joint type="hinge" axis="0 -1 0"/>
    <geom solref="0.02 1" solimp="0 0.9 0.01"/>
    <default class="finger">
      <site type="ellipsoid" material="site" group="3" size="0.025 0.03 0.025"/>
      <joint limited="true" damping="2.5"/>
    </default>
  </default>

  <worldbody>
    <light name="light" directional="true" pos="0 0 2" diffuse="0.6 0.6 0.6" specular="0.3 0.3 0.3"/>
    <geom name="ground" type="plane" material="grid" pos="0 0 0" size="0.6 0.2 10"/>
    <camera name="cam0" pos="0 -1 0.8" xyaxes="1 0 0  0 1 2"/>
    <camera name="cam1" pos="0 -1 0.4" xyaxes="1 0 0  0 0 1"/>

    <!-- the finger: proximal link, distal link, fingertip and two touch sites -->
    <body name="proximal" childclass="finger" pos="-0.2 0 0.4">
      <geom name="proximal_decoration" type="cylinder" material="decoration" size="0.034"
            fromto="0 -0.033 0  0 0.033 0"/>
      <joint name="proximal" range="-110 110" ref="-90"/>
      <geom name="proximal" type="capsule" material="self" size="0.03" fromto="0 0 0  0 0 -0.17"/>
      <body name="distal" childclass="finger" pos="0 0 -0.18">
        <joint name="distal" range="-110 110"/>
        <geom name="distal" type="capsule" material="self" size="0.028" fromto="0 0 0  0 0 -0.16"
              contype="0" conaffinity="0"/>
        <geom name="fingertip" type="capsule" material="effector" size="0.03" fromto="0 0 -0.13  0 0 -0.161"/>
        <site name="touchtop" pos="0.01 0 -0.17"/>
        <site name="touchbottom" pos="-0.01 0 -0.17"/>
      </body>
    </body>

    <!-- the spinner: two capsules on a damped hinge with friction, a visible tip -->
    <body name="spinner" pos="0.2 0 0.4">
      <joint name="hinge" damping="0.5" frictionloss="0.1"/>
      <geom name="cap1" type="capsule" material="self" size="0.04 0.09" pos="0.02 0 0"/>
      <geom name="cap2" type="capsule" material="self" size="0.04 0.09" pos="-0.02 0 0"/>
      <site name="tip" type="sphere" material="target" size="0.02" pos="0 0 0.13"/>
      <geom name="spinner_decoration" type="cylinder" material="decoration" size="0.02"
            fromto="0 -0.045 0  0 0.045 0"/>
    </body>

    <!-- the turn tasks move and resize this target every episode; spin hides it -->
    <site name="target" type="sphere" material="target" size="0.03" pos="0 0 0.4"/>
  </worldbody>

  <actuator>
    <motor name="proximal" joint="proximal" gear="30"/>
    <motor name="distal" joint="distal" gear="15"/>
  </actuator>

  <!-- every observation of the finger tasks is read from these sensors -->
  <sensor>
    <jointpos name="proximal" joint="proximal"/>
    <jointpos name="distal" joint="distal"/>
    <jointvel name="proximal_velocity" joint="proximal"/>
    <jointvel name="distal_velocity" joint="distal"/>
    <jointvel name="hinge_velocity" joint="hinge"/>
    <framepos name="tip" objtype="site" objname="tip"/>
    <framepos name="target" objtype="site" objname="target"/>
    <framepos name="spinner" objtype="xbody" objname="spinner"/>
    <touch name="touchtop" site="touchtop"/>
    <touch name="touchbottom" site="touchbottom"/>
    <framepos name="touchtop_pos" objtype="site" objname="touchtop"/>
    <framepos name="touchbottom_pos" objtype="site" objname="touchbottom"/>
  </sensor>
</mujoco>
