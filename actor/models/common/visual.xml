<!-- rcac: shared visual settings for every task model (headlight, near plane, shadow map size).
     Holds looks only; no physics belongs here. -->
<mujoco>
  <visual>
    <map znear="0.01"/>
    <quality shadowsize="2048"/>
    <headlight active="1" ambient="0.4 0.4 0.4" diffuse="0.8 0.8 0.8" specular="0.1 0.1 0.1"/>
  </visual>
</mujoco>
