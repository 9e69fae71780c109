<!-- Two Franka Emika Pandas on one table, 0.70 m apart (the dual_panda robot file), written
     from example-robot-data's panda.urdf by screwdq's URDF -> MJCF converter (models/mjcf.py:
     URDF inertias lumped per moving body, capsules for looks, position servos with gains
     derived from the inertias, a site at each hand's TCP).  Read back by models/mjcf_robot.py
     through MuJoCo's compiler: robot file dual_panda_mjcf.yaml. -->
<mujoco model="dual_panda">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true" />
  <option timestep="0.001" integrator="implicitfast" />
  <default>
    <geom contype="0" conaffinity="0" rgba="0.75 0.2 0.2 1" />
    <joint armature="0.05" damping="0.5" />
  </default>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" />
    <geom name="floor" type="plane" size="3 3 0.1" pos="0 0 -0.9" rgba="0.8 0.8 0.8 1" contype="1" conaffinity="1" />
    <body name="right_panda_joint1" pos="0 -0.35 0.333" quat="1 0 0 0" gravcomp="1">
      <inertial pos="0.003875 0.002081 -0.04762" mass="4.970684" fullinertia="0.70337 0.70661 0.009117 -0.000139 0.006772 0.019169" />
      <joint name="right_panda_joint1" type="hinge" axis="0 0 1" range="-2.8973 2.8973" />
      <geom type="sphere" size="0.045" />
      <body name="right_panda_joint2" pos="0 0 0" quat="0.707106781187 -0.707106781187 0 0" gravcomp="1">
        <inertial pos="-0.003141 -0.02872 0.003495" mass="0.646926" fullinertia="0.007962 0.02811 0.025995 -0.003925 0.010254 0.000704" />
        <joint name="right_panda_joint2" type="hinge" axis="0 0 1" range="-1.7628 1.7628" />
        <geom type="capsule" size="0.035" fromto="0 0 0 0 -0.316 0" />
        <geom type="sphere" size="0.045" />
        <body name="right_panda_joint3" pos="0 -0.316 0" quat="0.707106781187 0.707106781187 0 0" gravcomp="1">
          <inertial pos="0.027518 0.039252 -0.066502" mass="3.228604" fullinertia="0.037242 0.036155 0.01083 -0.004761 -0.011396 -0.012805" />
          <joint name="right_panda_joint3" type="hinge" axis="0 0 1" range="-2.8973 2.8973" />
          <geom type="capsule" size="0.035" fromto="0 0 0 0.0825 0 0" />
          <geom type="sphere" size="0.045" />
          <body name="right_panda_joint4" pos="0.0825 0 0" quat="0.707106781187 0.707106781187 0 0" gravcomp="1">
            <inertial pos="-0.05317 0.104419 0.027454" mass="3.587895" fullinertia="0.025853 0.019552 0.028323 0.007796 -0.001332 0.008641" />
            <joint name="right_panda_joint4" type="hinge" axis="0 0 1" range="-3.0718 -0.0698" />
            <geom type="capsule" size="0.035" fromto="0 0 0 -0.0825 0.384 0" />
            <geom type="sphere" size="0.045" />
            <body name="right_panda_joint5" pos="-0.0825 0.384 0" quat="0.707106781187 -0.707106781187 0 0" gravcomp="1">
              <inertial pos="-0.011953 0.041065 -0.038437" mass="1.225946" fullinertia="0.035549 0.029474 0.008627 -0.002117 -0.004037 0.000229" />
              <joint name="right_panda_joint5" type="hinge" axis="0 0 1" range="-2.8973 2.8973" />
              <geom type="sphere" size="0.045" />
              <body name="right_panda_joint6" pos="0 0 0" quat="0.707106781187 0.707106781187 0 0" gravcomp="1">
                <inertial pos="0.060149 -0.014117 -0.010517" mass="1.666555" fullinertia="0.001964 0.004354 0.005433 0.000109 -0.001158 0.000341" />
                <joint name="right_panda_joint6" type="hinge" axis="0 0 1" range="-0.0175 3.7525" />
                <geom type="capsule" size="0.035" fromto="0 0 0 0.088 0 0" />
                <geom type="sphere" size="0.045" />
                <body name="right_panda_joint7" pos="0.088 0 0" quat="0.707106781187 0.707106781187 0 0" gravcomp="1">
                  <inertial pos="0.00172087429763 0.00136035441716 0.100485281149" mass="1.495522" fullinertia="0.0165298537126 0.0141072486422 0.00667695555664 0.000394892297119 -0.000706695710615 -0.00105110532705" />
                  <joint name="right_panda_joint7" type="hinge" axis="0 0 1" range="-2.8973 2.8973" />
                  <geom type="sphere" size="0.045" />
                  <site name="right_panda_hand_tcp" pos="0 0 0.2104" quat="0.923879532511 0 0 -0.382683432365" size="0.02" />
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    <body name="left_panda_joint1" pos="0 0.35 0.333" quat="1 0 0 0" gravcomp="1">
      <inertial pos="0.003875 0.002081 -0.04762" mass="4.970684" fullinertia="0.70337 0.70661 0.009117 -0.000139 0.006772 0.019169" />
      <joint name="left_panda_joint1" type="hinge" axis="0 0 1" range="-2.8973 2.8973" />
      <geom type="sphere" size="0.045" />
      <body name="left_panda_joint2" pos="0 0 0" quat="0.707106781187 -0.707106781187 0 0" gravcomp="1">
        <inertial pos="-0.003141 -0.02872 0.003495" mass="0.646926" fullinertia="0.007962 0.02811 0.025995 -0.003925 0.010254 0.000704" />
        <joint name="left_panda_joint2" type="hinge" axis="0 0 1" range="-1.7628 1.7628" />
        <geom type="capsule" size="0.035" fromto="0 0 0 0 -0.316 0" />
        <geom type="sphere" size="0.045" />
        <body name="left_panda_joint3" pos="0 -0.316 0" quat="0.707106781187 0.707106781187 0 0" gravcomp="1">
          <inertial pos="0.027518 0.039252 -0.066502" mass="3.228604" fullinertia="0.037242 0.036155 0.01083 -0.004761 -0.011396 -0.012805" />
          <joint name="left_panda_joint3" type="hinge" axis="0 0 1" range="-2.8973 2.8973" />
          <geom type="capsule" size="0.035" fromto="0 0 0 0.0825 0 0" />
          <geom type="sphere" size="0.045" />
          <body name="left_panda_joint4" pos="0.0825 0 0" quat="0.707106781187 0.707106781187 0 0" gravcomp="1">
            <inertial pos="-0.05317 0.104419 0.027454" mass="3.587895" fullinertia="0.025853 0.019552 0.028323 0.007796 -0.001332 0.008641" />
            <joint name="left_panda_joint4" type="hinge" axis="0 0 1" range="-3.0718 -0.0698" />
            <geom type="capsule" size="0.035" fromto="0 0 0 -0.0825 0.384 0" />
            <geom type="sphere" size="0.045" />
            <body name="left_panda_joint5" pos="-0.0825 0.384 0" quat="0.707106781187 -0.707106781187 0 0" gravcomp="1">
              <inertial pos="-0.011953 0.041065 -0.038437" mass="1.225946" fullinertia="0.035549 0.029474 0.008627 -0.002117 -0.004037 0.000229" />
              <joint name="left_panda_joint5" type="hinge" axis="0 0 1" range="-2.8973 2.8973" />
              <geom type="sphere" size="0.045" />
              <body name="left_panda_joint6" pos="0 0 0" quat="0.707106781187 0.707106781187 0 0" gravcomp="1">
                <inertial pos="0.060149 -0.014117 -0.010517" mass="1.666555" fullinertia="0.001964 0.004354 0.005433 0.000109 -0.001158 0.000341" />
                <joint name="left_panda_joint6" type="hinge" axis="0 0 1" range="-0.0175 3.7525" />
                <geom type="capsule" size="0.035" fromto="0 0 0 0.088 0 0" />
                <geom type="sphere" size="0.045" />
                <body name="left_panda_joint7" pos="0.088 0 0" quat="0.707106781187 0.707106781187 0 0" gravcomp="1">
                  <inertial pos="0.00172087429763 0.00136035441716 0.100485281149" mass="1.495522" fullinertia="0.0165298537126 0.0141072486422 0.00667695555664 0.000394892297119 -0.000706695710615 -0.00105110532705" />
                  <joint name="left_panda_joint7" type="hinge" axis="0 0 1" range="-2.8973 2.8973" />
                  <geom type="sphere" size="0.045" />
                  <site name="left_panda_hand_tcp" pos="0 0 0.2104" quat="0.923879532511 0 0 -0.382683432365" size="0.02" />
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="right_panda_joint1" joint="right_panda_joint1" kp="273.7" kv="13.69" ctrlrange="-2.8973 2.8973" />
    <position name="right_panda_joint2" joint="right_panda_joint2" kp="4651" kv="232.6" ctrlrange="-1.7628 1.7628" />
    <position name="right_panda_joint3" joint="right_panda_joint3" kp="214" kv="10.7" ctrlrange="-2.8973 2.8973" />
    <position name="right_panda_joint4" joint="right_panda_joint4" kp="1093" kv="54.64" ctrlrange="-3.0718 -0.0698" />
    <position name="right_panda_joint5" joint="right_panda_joint5" kp="144.2" kv="7.212" ctrlrange="-2.8973 2.8973" />
    <position name="right_panda_joint6" joint="right_panda_joint6" kp="164.9" kv="8.243" ctrlrange="-0.0175 3.7525" />
    <position name="right_panda_joint7" joint="right_panda_joint7" kp="90.69" kv="4.535" ctrlrange="-2.8973 2.8973" />
    <position name="left_panda_joint1" joint="left_panda_joint1" kp="273.7" kv="13.69" ctrlrange="-2.8973 2.8973" />
    <position name="left_panda_joint2" joint="left_panda_joint2" kp="4651" kv="232.6" ctrlrange="-1.7628 1.7628" />
    <position name="left_panda_joint3" joint="left_panda_joint3" kp="214" kv="10.7" ctrlrange="-2.8973 2.8973" />
    <position name="left_panda_joint4" joint="left_panda_joint4" kp="1093" kv="54.64" ctrlrange="-3.0718 -0.0698" />
    <position name="left_panda_joint5" joint="left_panda_joint5" kp="144.2" kv="7.212" ctrlrange="-2.8973 2.8973" />
    <position name="left_panda_joint6" joint="left_panda_joint6" kp="164.9" kv="8.243" ctrlrange="-0.0175 3.7525" />
    <position name="left_panda_joint7" joint="left_panda_joint7" kp="90.69" kv="4.535" ctrlrange="-2.8973 2.8973" />
  </actuator>
</mujoco>
