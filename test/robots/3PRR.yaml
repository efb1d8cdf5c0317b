# Planar 3-PRR (2T1R), a structure that is not in config/robots (a test robot).
# Each leg: an active linear carriage on a straight rail in the base plane, a passive revolute
# joint on the carriage, one rod, and the passive revolute coupling joint on the platform. The
# rail of leg i runs tangentially (along y of A_i) at distance rb from the centre, x of A_i points
# radially outward; MDH row 1 turns z onto the rail (alpha = -pi/2) so the carriage moves along it,
# row 2 turns it back normal to the plane.
# Dimensions: our choice, a bench-top planar stage like the common 3-PRR prototypes in the
# literature (rail circle 0.5 m, rod 0.45 m, platform radius 0.15 m). Masses/inertias: aluminium
# carriage block 0.10 x 0.06 x 0.05 m (0.8 kg), rod 0.6 kg (m*l^2/12 transversally), platform plate
# 1.8 kg; every inertia is the principal one of that body rotated by a small angle about x, y and z
# (full tensors, positive definite), every CoM is off the body axes in all three directions.
name: 3PRR
description: Planar 3-PRR (2T1R) test robot, active prismatic carriages on tangential rails
platform_dof: [x, y, rz]
euler: xyz
gravity: [0, 0, -9.81]
constants:
  l: 0.45
  rb: 0.50
  rp: 0.15
chain:
  - {type: P, alpha: -pi/2}         # q1, active carriage along y of A_i
  - {type: R, alpha: pi/2}          # q2, revolute on the carriage, normal to the plane
  - {type: R, d: l}                 # q3: coupling joint at the end of the rod
coupling_joint: 3
links:
  - {mass: 0.8, com: [0.012, -0.006, 0.018],
     inertia: [0.00042792, 0.00081868, 0.00090006, -8.143e-05, -4.638e-05, -2.04e-05]}
  - {mass: 0.6, com: [0.22, 0.008, -0.011],
     inertia: [0.00020876, 0.01006572, 0.01014553, 0.00079464, 0.00049896, -5.415e-05]}
platform:
  mass: 1.8
  com: [0.006, -0.004, 0.012]
  inertia: [0.01132972, 0.01274646, 0.02192382, -0.00068427, -0.00053094, -0.00071104]
legs:
  - base: {position: [rb, 0, 0], euler: [0, 0, 0]}
    coupling: [rp, 0, 0]
    active_joint: 1
    ik_seed: [0.283, -2.462]
  - base: {position: ["rb*cos(2*pi/3)", "rb*sin(2*pi/3)", 0], euler: [0, 0, "2*pi/3"]}
    coupling: ["rp*cos(2*pi/3)", "rp*sin(2*pi/3)", 0]
    active_joint: 1
    ik_seed: [0.283, -2.462]
  - base: {position: ["rb*cos(4*pi/3)", "rb*sin(4*pi/3)", 0], euler: [0, 0, "4*pi/3"]}
    coupling: ["rp*cos(4*pi/3)", "rp*sin(4*pi/3)", 0]
    active_joint: 1
    ik_seed: [0.283, -2.462]
home:
  position: [0, 0, 0]
  euler: [0, 0, 0]
