<mujoco>
  <body name="r_shoulder" pos="0 -0.2 0.1" zaxis="0 -1 1">
    <joint name="r_pitch" class="arm"/>
    <joint name="r_roll" class="arm" axis="1 0 0" range="-60 60"/>
    <geom type="sphere" size="0.04"/>
    <body name="r_upper" pos="0.3 0 0" euler="10 20 30">
      <joint name="r_elbow" class="arm" ref="15"/>
      <geom class="arm" fromto="0 0 0 0.25 0 0"/>
      <body name="r_hand" pos="0.25 0 0" quat="0.9 0.1 0.3 0.2">
        <site name="r_tip" pos="0.05 0.01 0" xyaxes="0 0 1 0 1 0"/>
      </body>
    </body>
  </body>
</mujoco>
