<!-- Test MJCF (tests/test_mjcf_robot.py): a torso hinge shared by two small arms, written the way
     MuJoCo files are: default classes, angles in degrees, euler / axisangle / xyaxes / zaxis
     orientations, a joint ref, a slide, an included file, site tips, and a free body and a ball
     joint off the arms' paths. -->
<mujoco model="torso_arms">
  <compiler angle="degree" autolimits="true"/>
  <default>
    <joint damping="0.1"/>
    <default class="arm">
      <joint type="hinge" axis="0 1 0" range="-120 120"/>
      <geom type="capsule" size="0.03"/>
    </default>
  </default>
  <worldbody>
    <body name="pedestal" pos="0.1 -0.05 0.4" euler="0 0 30">
      <geom type="box" size="0.1 0.1 0.1"/>
      <body name="torso" pos="0 0 0.2" axisangle="1 1 0 20">
        <joint name="waist" type="hinge" axis="0 0 1" range="-90 90" ref="10"/>
        <geom type="sphere" size="0.05"/>
        <include file="mjcf_torso_arms_right.xml"/>
        <body name="l_shoulder" pos="0 0.2 0.1" xyaxes="0 1 0 -1 0 0">
          <joint name="l_lift" type="slide" axis="0 0 1" range="-0.1 0.2"/>
          <geom type="sphere" size="0.04"/>
          <body name="l_upper" pos="0.05 0 0.05" euler="90 0 -45">
            <joint name="l_elbow" class="arm" ref="-20"/>
            <geom class="arm" fromto="0 0 0 0.25 0 0"/>
            <site name="l_tip" pos="0.25 0 0" euler="0 90 15"/>
          </body>
        </body>
      </body>
    </body>
    <body name="ball_pendulum" pos="1 1 1">
      <joint name="swing" type="ball"/>
      <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.02"/>
    </body>
    <body name="loose_box" pos="-1 0 0.5">
      <freejoint name="loose"/>
      <geom type="box" size="0.05 0.05 0.05"/>
    </body>
  </worldbody>
</mujoco>
