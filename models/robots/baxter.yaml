# Rethink Baxter (example-robot-data), the robot of the thesis: both arms from the torso
# base frame to the hand frames of Tables 2.3/2.4.  Libraries: baxter_right, baxter_left,
# baxter_dual (reference = right arm, as in chapter 2).
name: baxter
urdf: erd:baxter_description/urdf/baxter.urdf
arms:
  - {name: right, base: base, tip: right_hand_link}
  - {name: left, base: base, tip: left_hand_link}
dual: {reference: right, tool: left}
