# Asymmetric hexapod (3T3R): three UPS legs (the shared chain, active prismatic q3) alternating with
# three RUS legs (their own chain and links, active revolute crank q1). Full inertias and 3-D
# centres of mass everywhere.
name: asym_3UPS_3RUS
description: Asymmetric 3T3R hexapod with three UPS and three RUS legs (per-leg chain and links)
platform_dof: [x, y, z, rx, ry, rz]
euler: xyz
gravity: [0, 0, -9.81]
constants:
  rb: 0.50
  rp: 0.30
  l1: 0.15
  l2: 0.62
chain:                                # UPS
  - {type: R}                         # q1 \ base universal joint
  - {type: R, alpha: pi/2}            # q2 /
  - {type: P, alpha: pi/2}            # q3, active prismatic
  - {type: R}                         # q4: coupling joint \
  - {type: R, alpha: pi/2}            # q5                  | spherical
  - {type: R, alpha: pi/2}            # q6                 /
coupling_joint: 4
links:
  - {mass: 0.05, com: [0.001, -0.002, 0.0015],
     inertia: [5.1e-06, 5.3e-06, 8.2e-06, 2e-07, -1e-07, 1.5e-07]}
  - {mass: 2.0, com: [0.004, -0.15, 0.006],
     inertia: [0.0267, 0.0021, 0.0265, 0.0003, -0.0002, 0.0004]}
  - {mass: 1.0, com: [0.003, -0.005, -0.20],
     inertia: [0.0133, 0.0131, 0.00055, -0.0002, 0.0001, 0.00015]}
platform:
  mass: 10.0
  com: [0.006, -0.004, 0.02]
  inertia: [0.236, 0.234, 0.45, -0.003, 0.002, -0.0025]
legs:
  - base: {position: ["rb*cos(-pi/12)", "rb*sin(-pi/12)", 0], euler: ["-pi/2", "pi/12", "-pi/2"]}
    coupling: ["rp*cos(-pi/4)", "rp*sin(-pi/4)", 0]
    active_joint: 3
    ik_seed: [-0.38, 1.34, 0.66]
  - base: {position: ["rb*cos(pi/12)", "rb*sin(pi/12)", 0], euler: ["-pi/2", "-pi/12", 0]}
    coupling: ["rp*cos(pi/4)", "rp*sin(pi/4)", 0]
    active_joint: 1
    ik_seed: [-0.796, -1.385, 0.244]
    chain: &rus                       # RUS: active crank, universal joint, spherical coupling
      - {type: R}                     # q1, active crank
      - {type: R, d: l1}              # q2 \ universal joint at the crank end
      - {type: R, alpha: pi/2}        # q3 /
      - {type: R, d: l2}              # q4: coupling joint \
      - {type: R, alpha: pi/2}        # q5                  | spherical
      - {type: R, alpha: pi/2}        # q6                 /
    links: &rus_links
      - {mass: 0.3, com: [0.075, 0.004, -0.006],
         inertia: [4.717e-05, 0.00055162, 0.00057621, -7.761e-05, -5.361e-05, -1.202e-05]}
      - {mass: 0.03, com: [0.002, -0.001, 0.003],
         inertia: [2.07e-06, 3.09e-06, 3.84e-06, 5e-08, 3.4e-07, -3.1e-07]}
      - {mass: 0.4, com: [0.31, -0.005, 0.004],
         inertia: [7.2e-05, 0.0128, 0.01285, -0.00011, 7.9e-05, 7.1e-06]}
  - base: {position: ["rb*cos(7*pi/12)", "rb*sin(7*pi/12)", 0], euler: ["-pi/2", "-7*pi/12", "-pi/2"]}
    coupling: ["rp*cos(5*pi/12)", "rp*sin(5*pi/12)", 0]
    active_joint: 3
    ik_seed: [-0.38, 1.34, 0.66]
  - base: {position: ["rb*cos(3*pi/4)", "rb*sin(3*pi/4)", 0], euler: ["-pi/2", "-3*pi/4", 0]}
    coupling: ["rp*cos(11*pi/12)", "rp*sin(11*pi/12)", 0]
    active_joint: 1
    ik_seed: [-0.796, -1.385, 0.244]
    chain: *rus
    links: *rus_links
  - base: {position: ["rb*cos(5*pi/4)", "rb*sin(5*pi/4)", 0], euler: ["-pi/2", "-5*pi/4", "-pi/2"]}
    coupling: ["rp*cos(13*pi/12)", "rp*sin(13*pi/12)", 0]
    active_joint: 3
    ik_seed: [-0.38, 1.34, 0.66]
  - base: {position: ["rb*cos(17*pi/12)", "rb*sin(17*pi/12)", 0], euler: ["-pi/2", "-17*pi/12", 0]}
    coupling: ["rp*cos(19*pi/12)", "rp*sin(19*pi/12)", 0]
    active_joint: 1
    ik_seed: [-0.796, -1.385, 0.244]
    chain: *rus
    links: *rus_links
home:
  position: [0, 0, 0.6]
  euler: [0, 0, 0]
