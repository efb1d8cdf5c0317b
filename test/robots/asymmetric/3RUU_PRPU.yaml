# Translational robot (3T0R) with a central constraining leg: three actuated RUU legs (the 4-RUU
# Schönflies limb of test/robots/full_frame/4RUU.yaml, 120° apart) and a passive central leg PRPU:
# a carriage along y, a swing arm about y with a telescope in the xz-plane, and a universal joint at
# the platform (axes y and x at home). Each RUU leg keeps its axes in one vertical plane, so its
# constraint couple is horizontal and the three legs keep the platform from tilting (rx, ry); all
# of the central leg's rotation axes are horizontal, so it keeps the platform from turning about z
# (rz), and its swing arm and telescope turn about y as the platform moves. Every leg is a full-frame
# leg (coupling_euler: its last frame is fixed to the platform); the central leg has its own chain
# and links and no actuator (active_joint: []); its carriage, arm, telescope and cross carry mass.
# Dimensions and masses: our choice (bench-top size); every inertia is a full tensor and every
# CoM is off the body axes in all three directions.
name: asym_3RUU_PRPU
description: 3T0R robot, three actuated RUU legs and a passive central PRPU leg (full-frame, per-leg structure)
platform_dof: [x, y, z]
euler: zyx
gravity: [0, 0, -9.81]
constants:
  l1: 0.25
  l2: 0.30
  rb: 0.35
  rp: 0.10
  tp: 0.06                          # tangential offset of B_i of the RUU legs
  hc: 0.13                          # height of the central leg's base
chain:                              # RUU
  - {type: R}                       # q1, active, vertical
  - {type: R, d: l1}                # q2  \ universal joint at the crank end (cross: body 2)
  - {type: R, alpha: pi/2}          # q3  /
  - {type: R, d: l2}                # q4  \ universal joint at the platform (cross: body 4)
  - {type: R, alpha: "-pi/2"}       # q5  / coupling joint, vertical, fixed to the platform
coupling_joint: 5
links:
  - {mass: 0.40, com: [0.12, 0.004, -0.006],
     inertia: [0.00006, 0.00215, 0.00218, -0.00002, 0.00001, -0.000005]}
  - {mass: 0.05, com: [0.002, -0.001, 0.003],
     inertia: [0.0000062, 0.0000083, 0.0000091, 0.0000003, -0.0000002, 0.0000004]}
  - {mass: 0.15, com: [0.15, -0.005, 0.004],
     inertia: [0.00003, 0.00114, 0.00116, -0.00004, 0.00002, 0.000003]}
  - {mass: 0.06, com: [0.003, 0.002, -0.002],
     inertia: [0.0000071, 0.0000095, 0.0000102, -0.0000004, 0.0000003, 0.0000002]}
platform:
  mass: 1.1
  com: [0.004, -0.003, -0.010]
  inertia: [0.0042, 0.0047, 0.0081, -0.00012, 0.00021, -0.00005]
legs:
  - base: {position: [rb, 0, 0], euler: [0, 0, 0]}
    coupling: [rp, tp, 0]
    coupling_euler: [0, 0, 0]
    active_joint: 1
    ik_seed: [4.05, -2.03, -0.73, 0.73, -1.97]
  - base: {position: ["rb*cos(2*pi/3)", "rb*sin(2*pi/3)", 0], euler: ["2*pi/3", 0, 0]}
    coupling: ["rp*cos(2*pi/3) - tp*sin(2*pi/3)", "rp*sin(2*pi/3) + tp*cos(2*pi/3)", 0]
    coupling_euler: ["2*pi/3", 0, 0]
    active_joint: 1
    ik_seed: [4.05, -2.03, -0.73, 0.73, -1.97]
  - base: {position: ["rb*cos(4*pi/3)", "rb*sin(4*pi/3)", 0], euler: ["4*pi/3", 0, 0]}
    coupling: ["rp*cos(4*pi/3) - tp*sin(4*pi/3)", "rp*sin(4*pi/3) + tp*cos(4*pi/3)", 0]
    coupling_euler: ["4*pi/3", 0, 0]
    active_joint: 1
    ik_seed: [4.05, -2.03, -0.73, 0.73, -1.97]
  - base: {position: [0.015, -0.021, hc], euler: [0, 0, "-pi/2"]}   # the central leg: z_A along y
    coupling: [0.005, 0.004, 0.03]
    coupling_euler: [0, pi/2, 0]                              # z5 along x_P
    active_joint: []                                          # passive
    ik_seed: [0.02, 3.1416, 0.3, -1.5708, 0.0]
    chain:
      - {type: P}                       # q1: carriage along y (body 1)
      - {type: R}                       # q2: swing arm about y (body 2)
      - {type: P, alpha: pi/2}          # q3: telescope in the xz-plane (body 3)
      - {type: R, alpha: "-pi/2"}       # q4  \ universal joint at the platform (cross: body 4), axis y
      - {type: R, alpha: pi/2}          # q5  / coupling joint, horizontal, fixed to the platform
    links:
      - {mass: 0.80, com: [0.010, -0.008, 0.040],
         inertia: [0.0021, 0.0019, 0.0012, 0.00011, -0.00007, 0.00005]}
      - {mass: 0.30, com: [0.006, 0.012, 0.030],
         inertia: [0.00052, 0.00047, 0.00021, -0.00003, 0.00004, 0.00002]}
      - {mass: 0.40, com: [0.004, -0.007, -0.150],
         inertia: [0.0031, 0.0030, 0.00018, 0.00002, -0.00006, 0.00004]}
      - {mass: 0.05, com: [0.002, -0.001, 0.003],
         inertia: [0.0000062, 0.0000083, 0.0000091, 0.0000003, -0.0000002, 0.0000004]}
home:
  position: [0.01, -0.005, -0.20]
  euler: [0, 0, 0]
