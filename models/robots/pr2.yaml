# Willow Garage PR2 (example-robot-data): both 7-dof arms from the torso lift link to the
# gripper tool frames.  Libraries: pr2_right, pr2_left, pr2_dual.
name: pr2
urdf: erd:pr2_description/urdf/pr2.urdf
arms:
  - {name: right, base: torso_lift_link, tip: r_gripper_tool_frame}
  - {name: left, base: torso_lift_link, tip: l_gripper_tool_frame}
dual: {reference: right, tool: left}
