# Planar 3-RRR (2T1R). Leg MDH rows: Job 2018, Table 5.1 (right part, modified DH).
# Dimensions: a symmetric 3-RRR of bench-top size (base radius 0.6 m, links 0.40/0.35 m), as in
# the definition contract's example; link masses for aluminium tubes of about 3 kg/m, inertias of
# slender rods about their CoM (m*l^2/12 about the transverse axes, small about the rod axis).
name: 3RRR
description: Planar 3-RRR (2T1R), leg MDH per Job 2018, Table 5.1
platform_dof: [x, y, rz]
euler: xyz
gravity: [0, 0, -9.81]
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
  - {mass: 1.2, com: [0.20, 0, 0], inertia: [0.0005, 0.016, 0.016, 0, 0, 0]}
  - {mass: 0.9, com: [0.175, 0, 0], inertia: [0.0004, 0.0092, 0.0092, 0, 0, 0]}
platform:
  mass: 2.5
  com: [0, 0, 0]
  inertia: [0.02, 0.02, 0.04, 0, 0, 0]
legs:
  - base: {position: [rb, 0, 0], euler: [0, 0, 0]}
    coupling: [rp, 0, 0]
    active_joint: 1
    ik_seed: [2.3, 1.86]
  - base: {position: ["rb*cos(2*pi/3)", "rb*sin(2*pi/3)", 0], euler: [0, 0, "2*pi/3"]}
    coupling: ["rp*cos(2*pi/3)", "rp*sin(2*pi/3)", 0]
    active_joint: 1
    ik_seed: [2.3, 1.86]
  - base: {position: ["rb*cos(4*pi/3)", "rb*sin(4*pi/3)", 0], euler: [0, 0, "4*pi/3"]}
    coupling: ["rp*cos(4*pi/3)", "rp*sin(4*pi/3)", 0]
    active_joint: 1
    ik_seed: [2.3, 1.86]
home:
  position: [0, 0, 0]
  euler: [0, 0, 0]
