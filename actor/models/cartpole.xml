<!-- rcac: cart-pole with one pole (DMC cartpole_swingup), written from dmc-tasks.md §2.2.
     Element order fixes body/geom/camera ids that the task code and the tests rely on: do not reorder. -->
<mujoco model="cart-pole">
  <include file="./common/skybox.xml"/>
  <include file="./common/visual.xml"/>
  <include file="./common/materials.xml"/>

  <option timestep="0.01" integrator="RK4">
    <flag energy="enable" contact="disable"/>
  </option>

  <default>
    <default class="pole">
      <geom type="capsule" material="self" size="0.045" fromto="0 0 0  0 0 1" mass="0.1"/>
      <joint type="hinge" axis="0 1 0" damping="2e-6"/>
    </default>
  </default>

  <worldbody>
    <light name="light" pos="0 0 6"/>
    <camera name="fixed" pos="0 -4 1" zaxis="0 -1 0"/>
    <camera name="lookatcart" pos="0 -2 2" mode="targetbody" target="cart"/>

    <geom name="floor" type="plane" material="grid" pos="0 0 -0.05" size="4 4 0.2"/>
    <geom name="rail1" type="capsule" material="decoration" pos="0 0.07 1"  size="0.02 2" zaxis="1 0 0"/>
    <geom name="rail2" type="capsule" material="decoration" pos="0 -0.07 1" size="0.02 2" zaxis="1 0 0"/>

    <body name="cart" pos="0 0 1">
      <joint name="slider" type="slide" axis="1 0 0" limited="true" range="-1.8 1.8"
             solreflimit="0.08 1" damping="5e-4"/>
      <geom name="cart" type="box" material="self" size="0.2 0.15 0.1" mass="1"/>
      <body name="pole_1" childclass="pole">
        <joint name="hinge_1"/>
        <geom name="pole_1"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="slide" joint="slider" gear="10" ctrllimited="true" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
