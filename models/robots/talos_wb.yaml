# PAL Robotics TALOS (example-robot-data, reduced model), whole body: both 7-dof arms from
# the root link base_link, through the two torso joints, to the last arm links.  The torso
# joints are on both arms' paths and are one entry each of the dual arm's q:
# q = [torso_1, torso_2; right arm (7); left arm (7)], 16 joints.
# Libraries: talos_wb_right, talos_wb_left (9 joints each), talos_wb_dual (16).
name: talos_wb
urdf: erd:talos_data/robots/talos_reduced.urdf
arms:
  - {name: right, base: base_link, tip: arm_right_7_link}
  - {name: left, base: base_link, tip: arm_left_7_link}
dual: {reference: right, tool: left}
