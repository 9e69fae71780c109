# Two Franka Emika Pandas as one MJCF model (dual_panda_mjcf.xml, written from the URDF):
# arms from MuJoCo's worldbody to the TCP sites; q = MuJoCo's qpos of each arm's joints.
# The MuJoCo scene is the file itself.  Libraries: dual_panda_mjcf_right, _left, _dual.
name: dual_panda_mjcf
mjcf: dual_panda_mjcf.xml
arms:
  - {name: right, base: world, tip: right_panda_hand_tcp}
  - {name: left, base: world, tip: left_panda_hand_tcp}
dual: {reference: right, tool: left}
