# AR10-like hand: index finger and thumb, authored after thesis Fig. 3.1 (chapter 3).
#
# No public AR10 model carries the four-bar; these dimensions are our own, chosen
# to be plausible for a human-sized hand (index ~93 mm MCP→tip) and to keep the
# four-bar crossed (and far from its toggle positions) over the whole slider range.
# Units: lengths in mm, angles in degrees, masses in g (converted to SI on load).
#
# Hand frame Σ0 (the index-finger base frame of §3.2.1): origin at the index MCP
# joint C, x along the straight index finger, index joint axes along +z, flexion
# positive about +z (the finger curls toward +y: the palm faces +y).
#
# Lead-screw triangles (ΔBCD, ΔEHG, thumb alike): two sides of fixed length
# b (joint → B on the parent link) and c (joint → D on the child link) meet at
# the joint; the lead screw sets the third side, the slider length s = |BD|.
# (3.1): θ = acos((b² + c² − s²)/(2bc)) is the included angle; gamma0 is θ at
# the home (straight) configuration, so the joint displacement is β = θ − gamma0.
# eps_b is the direction of B in the joint's plane, measured about the joint axis
# from the child link's home direction (x of the joint frame).
#
# Crossed four-bar HF–FJ–JK–KH (distal phalanx): H = PIP joint, F = DIP joint,
# |HF| = p (= the middle phalanx), K on the proximal phalanx with |HK| = g,
# J on the distal phalanx with |FJ| = h, a rod KJ of length q crossing HF.
# phi0 is φ (the angle from HK to HF, about +z) at home; φ = phi0 + β2.
# (3.2) with the crossed root needs sin φ < 0: φ ∈ [−116°, −27°] over the range.
name: ar10_like
units: {length: mm, angle: deg, mass: g}

index:
  proximal_length: 45.0       # C → H (MCP → PIP)
  distal_length: 22.0         # F → fingertip (DIP → tip); middle phalanx = four_bar.p
  mcp_triangle:               # ΔBCD, slider 1: B on the palm, D on the proximal phalanx
    b: 30.0                   # b1 = |CB|
    c: 12.0                   # c1 = |CD|
    gamma0: 45.0              # θ_i1 at home (straight finger)
    eps_b: 200.0
    slider_range: [23.0, 38.5]   # s1 [mm]: β1 ≈ −0.5° … 84°
  pip_triangle:               # ΔEHG, slider 2: E on the proximal, G on the middle phalanx
    b: 20.0                   # b2 = |HE|
    c: 8.0                    # c2 = |HG|
    gamma0: 40.0              # θ_i2 at home
    eps_b: 185.0
    slider_range: [14.5, 25.5]   # s2 [mm]: β2 ≈ −1° … 88°
  four_bar:
    p: 26.0                   # |HF| (middle phalanx, PIP → DIP)
    q: 24.0                   # |KJ| (coupler rod)
    g: 6.0                    # |HK| (on the proximal phalanx)
    h: 7.0                    # |FJ| (distal lever)
    phi0: -115.0              # φ at home; coupling ratio f = dβ3/dβ2 ≈ 0.76 … 0.89

thumb:
  # Two lead-screw joints in series with non-coplanar (skew) axes (§3.2.2).
  base_point: [-35.0, 5.0, 25.0]        # on joint axis t1 (CMC), hand frame
  axis1: [-1.0, 0.15, -0.1]             # t1: opposition (along the palm), swings the thumb over the palm
  proximal_direction: [0.55, 0.35, 0.75]  # home direction of the proximal segment
  proximal_length: 45.0                 # base_point → joint t2
  axis2: [-0.75, 0.0, 0.55]             # t2: flexion (normal to the proximal segment)
  distal_length: 40.0                   # joint t2 → thumb tip (straight at home)
  t1_triangle: {b: 25.0, c: 10.0, gamma0: 50.0, eps_b: 200.0, slider_range: [20.0, 31.0]}
  t2_triangle: {b: 20.0, c: 8.0, gamma0: 45.0, eps_b: 190.0, slider_range: [15.3, 24.3]}

# Fingertip frames: index tip at F + distal_length·x, orientation of Σ0; thumb tip at
# joint t2 + distal_length·(proximal_direction), x along the thumb, z along axis2.

mjcf:
  masses: {palm: 300.0, index_proximal: 15.0, index_middle: 9.0, index_distal: 6.0,
           thumb_proximal: 18.0, thumb_distal: 10.0, screw: 3.0, nut: 2.0, rod: 1.0}
  slider_kp: 20000.0          # position actuator on each lead-screw slide [N/m] (stiff: a lead
                              # screw barely back-drives; droop under the fingers' weight < 0.1 mm)
  slider_kv: 600.0            # its velocity damping [N·s/m] (overdamped, τ ≈ kv/kp = 30 ms)
  joint_damping: 0.0005       # [N·m·s/rad] on the phalanx hinges
  armature: 1.0e-6            # [kg·m²] on every hinge
  slider_armature: 0.5        # [kg] reflected rotor inertia of a lead-screw drive on its slide
                              # (J_motor (2π/lead)² ≈ 1e-8 kg·m² · (2π/0.9 mm)²); the screw is
                              # hard to back-drive, so the slide behaves as a stiff position servo
  timestep: 0.0005            # [s]
  equality_solref: [0.002, 1.0]   # stiff connect constraints (time constant, damping ratio)
  equality_solimp: [0.99, 0.999, 0.0001, 0.5, 2]

# Mount on Baxter's right wrist (Fig. 3.7): pose of Σ0 in right_hand_link.
mount:
  robot: baxter                                 # the robot file (shipped name or path) ...
  arm: right                                    # ... and its arm whose tip carries the hand
  parent_site: right_hand_link
  position: [0.0, 0.0, 30.0]                    # mm
  quaternion_wxyz: [0.70710678, 0.0, -0.70710678, 0.0]   # hand x → link z (fingers point out)
