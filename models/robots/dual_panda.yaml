# Two Franka Emika Pandas (example-robot-data) on one table, 0.70 m apart, facing the
# same way.  Libraries: dual_panda_right, dual_panda_left, dual_panda_dual.
name: dual_panda
urdf: erd:panda_description/urdf/panda.urdf
arms:
  - name: right
    base: panda_link0
    tip: panda_hand_tcp
    placement: {position: [0, -0.35, 0], quaternion_wxyz: [1, 0, 0, 0]}
  - name: left
    urdf: erd:panda_description/urdf/panda.urdf
    base: panda_link0
    tip: panda_hand_tcp
    placement: {position: [0, 0.35, 0], quaternion_wxyz: [1, 0, 0, 0]}
dual: {reference: right, tool: left}
