# Linear Delta as 3-PUU (3T0R), a structure that is not in config/robots (a test robot).
# Each leg: an active vertical carriage (prismatic along z of A_i), a universal joint on the
# carriage (q2 about the horizontal tangent of the base circle, q3 normal to it), one rod of length
# l, and a universal coupling joint on the platform (massless, not in the dynamics), the single-rod
# model of the parallelogram as in the thesis's Delta (Job 2018, §5.1.3). x of A_i points radially
# outward from the column axis, z up.
# Dimensions: our choice, of the size of common linear-Delta 3-D printers / pick-and-place units
# (columns on a 0.30 m circle, rods 0.40 m, effector radius 0.06 m, rod at about 53 degrees from the
# horizontal at home). Masses: carriage 0.5 kg, universal-joint cross 0.05 kg, the two carbon rods
# of a parallelogram lumped into one 0.15 kg rod (m*l^2/12 transversally), effector 0.4 kg; every
# inertia is the principal one of that body rotated by small angles about x, y and z (full tensors,
# positive definite), every CoM is off the body axes in all three directions.
name: 3PUU
description: Linear Delta as 3-PUU (3T0R) test robot, active vertical carriages
platform_dof: [x, y, z]
euler: xyz
gravity: [0, 0, -9.81]
constants:
  l: 0.40
  rb: 0.30
  rp: 0.06
chain:
  - {type: P}                       # q1, active vertical carriage
  - {type: R, alpha: pi/2}          # q2  \ universal joint on the carriage
  - {type: R, alpha: pi/2}          # q3  /
  - {type: R, d: l}                 # q4: coupling joint (universal with q5)
  - {type: R, alpha: pi/2}          # q5
coupling_joint: 4
links:
  - {mass: 0.5, com: [0.004, -0.003, 0.008],
     inertia: [0.00040976, 0.00049614, 0.0005941, 2.719e-05, 1.288e-05, -2.426e-05]}
  - {mass: 0.05, com: [0.002, 0.001, -0.003],
     inertia: [4.09e-06, 5.32e-06, 6.59e-06, 2e-08, -4.5e-07, -7.5e-07]}
  - {mass: 0.15, com: [0.19, 0.006, -0.004],
     inertia: [3.028e-05, 0.00199351, 0.00200621, -0.00011827, -7.92e-05, -7.16e-06]}
platform:
  mass: 0.4
  com: [0.004, -0.005, -0.01]
  inertia: [0.00053743, 0.00057764, 0.00098494, -4.23e-05, 8.315e-05, 6.6e-07]
legs:
  - base: {position: [rb, 0, 0], euler: [0, 0, 0]}
    coupling: [rp, 0, 0]
    active_joint: 1
    ik_seed: [0.07, -2.214, 0]
  - base: {position: ["rb*cos(2*pi/3)", "rb*sin(2*pi/3)", 0], euler: [0, 0, "2*pi/3"]}
    coupling: ["rp*cos(2*pi/3)", "rp*sin(2*pi/3)", 0]
    active_joint: 1
    ik_seed: [0.07, -2.214, 0]
  - base: {position: ["rb*cos(4*pi/3)", "rb*sin(4*pi/3)", 0], euler: [0, 0, "4*pi/3"]}
    coupling: ["rp*cos(4*pi/3)", "rp*sin(4*pi/3)", 0]
    active_joint: 1
    ik_seed: [0.07, -2.214, 0]
home:
  position: [0, 0, -0.25]
  euler: [0, 0, 0]
