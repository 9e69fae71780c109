# Two Universal Robots UR5 (example-robot-data, joint-limited URDF: every joint in [-pi, pi])
# facing each other 1.0 m apart on one table -- a dual arm no code of screwdq names.
# Libraries: dual_ur5_right, dual_ur5_left, dual_ur5_dual.
name: dual_ur5
urdf: erd:ur_description/urdf/ur5_joint_limited_robot.urdf
arms:
  - name: right
    base: base_link
    tip: tool0
    # base x axis turned +90 deg about z: the right arm faces +y, towards the left one
    placement: {position: [0, -0.5, 0], quaternion_wxyz: [0.7071067811865476, 0, 0, 0.7071067811865476]}
  - name: left
    base: base_link
    tip: tool0
    placement: {position: [0, 0.5, 0], quaternion_wxyz: [0.7071067811865476, 0, 0, -0.7071067811865476]}
dual: {reference: right, tool: left}
