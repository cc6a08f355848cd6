<!-- rcac: the gradient sky with white random marks seen behind every task.
     Looks only; must stay the first texture (id 0) of each model. -->
<mujoco>
  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" width="800" height="800"
             rgb1="0.4 0.6 0.8" rgb2="0 0 0" mark="random" markrgb="1 1 1"/>
  </asset>
</mujoco>
