# Delta robot modelled as 3-RUU (3T0R), Job 2018, §5.1.3 after [LCGB06]: the parallelogram of each
# lower arm is replaced by one rod of length l2 between two universal joints; the platform only
# translates. Leg MDH rows: Job 2018, Table 5.3 (right part), used literally: q1 active revolute
# (shoulder), q2/q3 the elbow universal joint (q2 parallel to q1), rod l2, q4/q5 the coupling
# universal joint (massless, not in the dynamics; coupling point = origin of frame 4).
# Base frames A_i: origin on the base circle (radius rb), x radial outward, y pointing down,
# z tangent to the circle, i.e. the actuated axes are horizontal and tangent to the base circle;
# q1 > 0 turns the upper arm downwards.
# Dimensions: our choice, in the range of the common 1 kg-class pick-and-place Deltas (upper arm
# 0.3 m, lower arm 0.7 m, base radius 0.2 m, platform radius 0.05 m); Job 2018 gives none.
# Masses: upper arm 0.4 kg (aluminium/carbon tube, CoM at mid-length), universal-joint cross
# 0.05 kg, lower rod 0.2 kg (the two carbon rods of the parallelogram lumped into one), platform
# 0.5 kg; slender-rod inertias m*l^2/12 transversally.
name: delta
description: Delta robot as 3-RUU (3T0R), leg MDH per Job 2018, Table 5.3
platform_dof: [x, y, z]
euler: xyz
gravity: [0, 0, -9.81]
constants:
  l1: 0.30
  l2: 0.70
  rb: 0.20
  rp: 0.05
chain:
  - {type: R}                       # q1, active (shoulder)
  - {type: R, d: l1}                # q2  \ elbow universal joint
  - {type: R, alpha: pi/2}          # q3  /
  - {type: R, d: l2}                # q4: coupling joint (universal with q5)
  - {type: R, alpha: pi/2}          # q5
coupling_joint: 4
links:
  - {mass: 0.4, com: [0.15, 0, 0], inertia: [0.0001, 0.0030, 0.0030, 0, 0, 0]}
  - {mass: 0.05, com: [0, 0, 0], inertia: [0.000005, 0.000005, 0.000008, 0, 0, 0]}
  - {mass: 0.2, com: [0.35, 0, 0], inertia: [0.00002, 0.0082, 0.0082, 0, 0, 0]}
platform:
  mass: 0.5
  com: [0, 0, 0]
  inertia: [0.0006, 0.0006, 0.0010, 0, 0, 0]
legs:
  - base: {position: [rb, 0, 0], euler: ["-pi/2", 0, 0]}
    coupling: [rp, 0, 0]
    active_joint: 1
    ik_seed: [0.05, 2.22, 0.0]
  - base: {position: ["rb*cos(2*pi/3)", "rb*sin(2*pi/3)", 0], euler: ["-pi/2", "-2*pi/3", 0]}
    coupling: ["rp*cos(2*pi/3)", "rp*sin(2*pi/3)", 0]
    active_joint: 1
    ik_seed: [0.05, 2.22, 0.0]
  - base: {position: ["rb*cos(4*pi/3)", "rb*sin(4*pi/3)", 0], euler: ["-pi/2", "-4*pi/3", 0]}
    coupling: ["rp*cos(4*pi/3)", "rp*sin(4*pi/3)", 0]
    active_joint: 1
    ik_seed: [0.05, 2.22, 0.0]
home:
  position: [0, 0, -0.55]
  euler: [0, 0, 0]
