# 4-(P)RRR (3T1R), Job 2018, §5.1.4: a 3RRR-type planar leg on a vertical linear axis. Leg MDH rows:
# Job 2018, Table 5.4 (right part), used literally: q1 vertical prismatic, q2 and q3 revolute about
# vertical axes (links l1, l2), q4 the revolute coupling joint. Leg 1 actuates its prismatic
# joint q1 (the platform height), legs 2-4 their first revolute joint q2 (the planar motion);
# the prismatic joints of legs 2-4 are passive guides.
# Dimensions: our choice; the planar part copies 3RRR.yaml (rb = 0.6 m, rp = 0.15 m,
# l1 = 0.40 m, l2 = 0.35 m) with four legs at 90 deg; home height 0.3 m above the base plane.
# Masses: carriage of the linear axis 1.0 kg (compact block, CoM on the axis); links as in
# 3RRR.yaml (aluminium tubes ~3 kg/m, slender-rod inertias); platform 3.0 kg.
name: 4PRRR
description: 4-(P)RRR (3T1R), leg MDH per Job 2018, Table 5.4; leg 1 actuates q1, legs 2-4 q2
platform_dof: [x, y, z, rz]
euler: xyz
gravity: [0, 0, -9.81]
constants:
  l1: 0.40
  l2: 0.35
  rb: 0.60
  rp: 0.15
chain:
  - {type: P}                 # q1, vertical linear axis (active in leg 1)
  - {type: R}                 # q2 (active in legs 2-4)
  - {type: R, d: l1}          # q3
  - {type: R, d: l2}          # q4: coupling joint
coupling_joint: 4
links:
  - {mass: 1.0, com: [0, 0, 0], inertia: [0.0020, 0.0020, 0.0015, 0, 0, 0]}
  - {mass: 1.2, com: [0.20, 0, 0], inertia: [0.0005, 0.016, 0.016, 0, 0, 0]}
  - {mass: 0.9, com: [0.175, 0, 0], inertia: [0.0004, 0.0092, 0.0092, 0, 0, 0]}
platform:
  mass: 3.0
  com: [0, 0, 0]
  inertia: [0.025, 0.025, 0.045, 0, 0, 0]
legs:
  - base: {position: [rb, 0, 0], euler: [0, 0, 0]}
    coupling: [rp, 0, 0]
    active_joint: 1
    ik_seed: [0.3, 2.3, 1.86]
  - base: {position: [0, rb, 0], euler: [0, 0, "pi/2"]}
    coupling: [0, rp, 0]
    active_joint: 2
    ik_seed: [0.3, 2.3, 1.86]
  - base: {position: ["-rb", 0, 0], euler: [0, 0, pi]}
    coupling: ["-rp", 0, 0]
    active_joint: 2
    ik_seed: [0.3, 2.3, 1.86]
  - base: {position: [0, "-rb", 0], euler: [0, 0, "3*pi/2"]}
    coupling: [0, "-rp", 0]
    active_joint: 2
    ik_seed: [0.3, 2.3, 1.86]
home:
  position: [0, 0, 0.3]
  euler: [0, 0, 0]
