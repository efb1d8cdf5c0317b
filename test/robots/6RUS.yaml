# 6-RUS hexapod (3T3R), a structure that is not in config/robots (a test robot).
# Each leg: an active revolute crank (axis horizontal, tangent to the base circle), a universal
# joint at the crank end (q2 parallel to the crank axis, q3 normal to it), one rod, and a spherical
# coupling joint on the platform (massless, not in the dynamics). The six cranks sit in three pairs
# (pair k at 120 k degrees +- ab); the rods of a pair go to platform points at 120 k +- ap. Base
# frames as in the Delta definition: x radial outward, y down, z tangent to the base circle.
# Dimensions: our choice, of the size of the 6-RUS "Hexa"-type laboratory hexapods (base radius
# 0.25 m, cranks 0.15 m, rods 0.40 m, platform radius 0.10 m, platform 0.33 m below the cranks).
# Masses: crank 0.3 kg, universal-joint cross 0.03 kg, rod 0.12 kg (m*l^2/12 transversally),
# platform 1.2 kg; every inertia is the principal one of that body rotated by small angles about
# x, y and z (full tensors, positive definite), every CoM is off the body axes in all three
# directions.
name: 6RUS
description: 6-RUS hexapod (3T3R) test robot, active revolute cranks, spherical coupling
platform_dof: [x, y, z, rx, ry, rz]
euler: xyz
gravity: [0, 0, -9.81]
constants:
  l1: 0.15
  l2: 0.40
  rb: 0.25
  rp: 0.10
  ab: 0.2618                        # base pair half-angle (15 degrees)
  ap: 0.9                           # platform pair half-angle (51.6 degrees)
chain:
  - {type: R}                       # q1, active crank
  - {type: R, d: l1}                # q2  \ universal joint at the crank end
  - {type: R, alpha: pi/2}          # q3  /
  - {type: R, d: l2}                # q4: coupling joint \
  - {type: R, alpha: pi/2}          # q5                  | spherical
  - {type: R, alpha: pi/2}          # q6                 /
coupling_joint: 4
links:
  - {mass: 0.3, com: [0.075, 0.004, -0.006],
     inertia: [4.717e-05, 0.00055162, 0.00057621, -7.761e-05, -5.361e-05, -1.202e-05]}
  - {mass: 0.03, com: [0.002, -0.001, 0.003],
     inertia: [2.07e-06, 3.09e-06, 3.84e-06, 5e-08, 3.4e-07, -3.1e-07]}
  - {mass: 0.12, com: [0.21, -0.005, 0.004],
     inertia: [2.174e-05, 0.00159257, 0.00160369, -0.0001106, 7.945e-05, 7.13e-06]}
platform:
  mass: 1.2
  com: [0.005, 0.004, -0.012]
  inertia: [0.00405606, 0.00452601, 0.00791793, -0.00011546, -0.00021534, -0.00050028]
legs:
  - base: {position: ["rb*cos(0*pi/3 - ab)", "rb*sin(0*pi/3 - ab)", 0], euler: ["-pi/2", "-(0*pi/3 - ab)", 0]}
    coupling: ["rp*cos(0*pi/3 - ap)", "rp*sin(0*pi/3 - ap)", 0]
    active_joint: 1
    ik_seed: [0.509, 1.926, -0.149]
  - base: {position: ["rb*cos(0*pi/3 + ab)", "rb*sin(0*pi/3 + ab)", 0], euler: ["-pi/2", "-(0*pi/3 + ab)", 0]}
    coupling: ["rp*cos(0*pi/3 + ap)", "rp*sin(0*pi/3 + ap)", 0]
    active_joint: 1
    ik_seed: [0.509, 1.926, 0.149]
  - base: {position: ["rb*cos(2*pi/3 - ab)", "rb*sin(2*pi/3 - ab)", 0], euler: ["-pi/2", "-(2*pi/3 - ab)", 0]}
    coupling: ["rp*cos(2*pi/3 - ap)", "rp*sin(2*pi/3 - ap)", 0]
    active_joint: 1
    ik_seed: [0.509, 1.926, -0.149]
  - base: {position: ["rb*cos(2*pi/3 + ab)", "rb*sin(2*pi/3 + ab)", 0], euler: ["-pi/2", "-(2*pi/3 + ab)", 0]}
    coupling: ["rp*cos(2*pi/3 + ap)", "rp*sin(2*pi/3 + ap)", 0]
    active_joint: 1
    ik_seed: [0.509, 1.926, 0.149]
  - base: {position: ["rb*cos(4*pi/3 - ab)", "rb*sin(4*pi/3 - ab)", 0], euler: ["-pi/2", "-(4*pi/3 - ab)", 0]}
    coupling: ["rp*cos(4*pi/3 - ap)", "rp*sin(4*pi/3 - ap)", 0]
    active_joint: 1
    ik_seed: [0.509, 1.926, -0.149]
  - base: {position: ["rb*cos(4*pi/3 + ab)", "rb*sin(4*pi/3 + ab)", 0], euler: ["-pi/2", "-(4*pi/3 + ab)", 0]}
    coupling: ["rp*cos(4*pi/3 + ap)", "rp*sin(4*pi/3 + ap)", 0]
    active_joint: 1
    ik_seed: [0.509, 1.926, 0.149]
home:
  position: [0, 0, -0.33]
  euler: [0, 0, 0]
