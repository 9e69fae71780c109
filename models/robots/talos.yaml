# PAL Robotics TALOS (example-robot-data, reduced model): both 7-dof arms from the upper
# torso link to the last arm links.  Libraries: talos_right, talos_left, talos_dual.
name: talos
urdf: erd:talos_data/robots/talos_reduced.urdf
arms:
  - {name: right, base: torso_2_link, tip: arm_right_7_link}
  - {name: left, base: torso_2_link, tip: arm_left_7_link}
dual: {reference: right, tool: left}
