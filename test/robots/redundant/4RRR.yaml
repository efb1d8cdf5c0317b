# Planar 4-RRR (2T1R) with actuation redundancy: four legs with their first joint actuated for
# three DOF (n_a = 4 > n = 3). Leg MDH rows as the 3-RRR of Job 2018, Table 5.1; the legs sit at
# 0/90/180/270 deg. Test robot (not a product robot): the links and the platform carry full
# inertia tensors and CoMs off every axis, so that no term of the dynamics vanishes by symmetry.
name: redundant_4RRR
description: Planar 4-RRR (2T1R), four actuated legs for three DOF (actuation redundancy)
platform_dof: [x, y, rz]
euler: xyz
gravity: [0.3, -0.2, -9.81]
constants:
  l1: 0.40
  l2: 0.35
  rb: 0.60
  rp: 0.15
chain:
  - {type: R}                 # q1, active
  - {type: R, d: l1}          # q2
  - {type: R, d: l2}          # q3: coupling joint
coupling_joint: 3
links:
  - {mass: 1.2, com: [0.20, 0.012, -0.008], inertia: [0.0012, 0.016, 0.0165, 0.0002, -0.0003, 0.0001]}
  - {mass: 0.9, com: [0.175, -0.01, 0.015], inertia: [0.0008, 0.0092, 0.0095, -0.0001, 0.0002, 0.00015]}
platform:
  mass: 2.5
  com: [0.012, -0.008, 0.02]
  inertia: [0.022, 0.021, 0.038, 0.001, -0.0008, 0.0005]
legs:
  - base: {position: [rb, 0, 0], euler: [0, 0, 0]}
    coupling: [rp, 0, 0]
    active_joint: 1
    ik_seed: [2.3, 1.86]
  - base: {position: [0, rb, 0], euler: [0, 0, "pi/2"]}
    coupling: [0, rp, 0]
    active_joint: 1
    ik_seed: [2.3, 1.86]
  - base: {position: ["-rb", 0, 0], euler: [0, 0, pi]}
    coupling: ["-rp", 0, 0]
    active_joint: 1
    ik_seed: [2.3, 1.86]
  - base: {position: [0, "-rb", 0], euler: [0, 0, "3*pi/2"]}
    coupling: [0, "-rp", 0]
    active_joint: [1]
    ik_seed: [2.3, 1.86]
home:
  position: [0, 0, 0]
  euler: [0, 0, 0]
