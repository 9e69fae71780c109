# Willow Garage PR2 (example-robot-data), whole body: both 7-dof arms from base_link through
# the torso lift (prismatic) to the gripper tool frames.  The torso lift is on both arms'
# paths and is one entry of the dual arm's q: q = [torso_lift; right arm (7); left arm (7)],
# 15 joints.  Libraries: pr2_wb_right, pr2_wb_left (8 joints each), pr2_wb_dual (15).
name: pr2_wb
urdf: erd:pr2_description/urdf/pr2.urdf
arms:
  - {name: right, base: base_link, tip: r_gripper_tool_frame}
  - {name: left, base: base_link, tip: l_gripper_tool_frame}
dual: {reference: right, tool: left}
