# 6-RRRRRR hexapod (3T3R) beyond Job 2018's method restriction (test robot outside config/robots).
# The legs of test/robots/6RUS.yaml (active crank, universal joint at the crank end, one rod), with
# the spherical coupling written as three revolute rows q4, q5, q6 whose axes meet at B_i, and two
# massive wrist links: body 4 (moved by q4) and body 5 (moved by q5). The last frame (q6) is
# fixed to the platform (coupling_euler: its orientation at home with the wrist angles +-0.3,
# +-1.2, +-0.4 rad), so 5 joints move before the coupling joint 6. Dimensions as 6RUS; wrist
# links 0.04 and 0.03 kg with full inertias and 3-D CoMs (our choice).
name: RRRRRR6_wrist
description: 6-RRRRRR hexapod (3T3R), full-frame legs with two massive wrist links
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
  - {type: R, d: l2}                # q4  \ wrist at B_i (body 4 massive)
  - {type: R, alpha: pi/2}          # q5   | (body 5 massive)
  - {type: R, alpha: pi/2}          # q6  / coupling joint, fixed to the platform
coupling_joint: 6
links:
  - {mass: 0.3, com: [0.075, 0.004, -0.006],
     inertia: [4.717e-05, 0.00055162, 0.00057621, -7.761e-05, -5.361e-05, -1.202e-05]}
  - {mass: 0.03, com: [0.002, -0.001, 0.003],
     inertia: [2.07e-06, 3.09e-06, 3.84e-06, 5e-08, 3.4e-07, -3.1e-07]}
  - {mass: 0.12, com: [0.21, -0.005, 0.004],
     inertia: [2.174e-05, 0.00159257, 0.00160369, -0.0001106, 7.945e-05, 7.13e-06]}
  - {mass: 0.04, com: [0.003, -0.004, 0.006],
     inertia: [5.1e-06, 6.3e-06, 4.2e-06, 3e-07, -4e-07, 2e-07]}
  - {mass: 0.03, com: [-0.002, 0.005, 0.003],
     inertia: [3.3e-06, 2.9e-06, 4.1e-06, -2e-07, 1e-07, 3e-07]}
platform:
  mass: 1.2
  com: [0.005, 0.004, -0.012]
  inertia: [0.00405606, 0.00452601, 0.00791793, -0.00011546, -0.00021534, -0.00050028]
legs:
  - base: {position: ["rb*cos(0*pi/3 - ab)", "rb*sin(0*pi/3 - ab)", 0], euler: ["-pi/2", "-(0*pi/3 - ab)", 0]}
    coupling: ["rp*cos(0*pi/3 - ap)", "rp*sin(0*pi/3 - ap)", 0]
    coupling_euler: [-2.279178188875, -1.050958055951, 1.228324260557]
    active_joint: 1
    ik_seed: [0.509, 1.926, -0.149, 0.300, 1.200, 0.400]
  - base: {position: ["rb*cos(0*pi/3 + ab)", "rb*sin(0*pi/3 + ab)", 0], euler: ["-pi/2", "-(0*pi/3 + ab)", 0]}
    coupling: ["rp*cos(0*pi/3 + ap)", "rp*sin(0*pi/3 + ap)", 0]
    coupling_euler: [-0.284237625176, 0.425886644137, -3.128003972972]
    active_joint: 1
    ik_seed: [0.509, 1.926, 0.149, -0.300, -1.200, -0.400]
  - base: {position: ["rb*cos(2*pi/3 - ab)", "rb*sin(2*pi/3 - ab)", 0], euler: ["-pi/2", "-(2*pi/3 - ab)", 0]}
    coupling: ["rp*cos(2*pi/3 - ap)", "rp*sin(2*pi/3 - ap)", 0]
    coupling_euler: [1.901868254462, 0.107464028130, -1.310760776917]
    active_joint: 1
    ik_seed: [0.509, 1.926, -0.149, 0.300, 1.200, 0.400]
  - base: {position: ["rb*cos(2*pi/3 + ab)", "rb*sin(2*pi/3 + ab)", 0], euler: ["-pi/2", "-(2*pi/3 + ab)", 0]}
    coupling: ["rp*cos(2*pi/3 + ap)", "rp*sin(2*pi/3 + ap)", 0]
    coupling_euler: [-0.257384384015, -0.441975956816, -1.153592732390]
    active_joint: 1
    ik_seed: [0.509, 1.926, 0.149, -0.300, -1.200, -0.400]
  - base: {position: ["rb*cos(4*pi/3 - ab)", "rb*sin(4*pi/3 - ab)", 0], euler: ["-pi/2", "-(4*pi/3 - ab)", 0]}
    coupling: ["rp*cos(4*pi/3 - ap)", "rp*sin(4*pi/3 - ap)", 0]
    coupling_euler: [-2.091899758275, 0.864301838311, 2.279361864464]
    active_joint: 1
    ik_seed: [0.509, 1.926, -0.149, 0.300, 1.200, 0.400]
  - base: {position: ["rb*cos(4*pi/3 + ab)", "rb*sin(4*pi/3 + ab)", 0], euler: ["-pi/2", "-(4*pi/3 + ab)", 0]}
    coupling: ["rp*cos(4*pi/3 + ap)", "rp*sin(4*pi/3 + ap)", 0]
    coupling_euler: [0.506957266987, 0.014598514406, 0.995148737321]
    active_joint: 1
    ik_seed: [0.509, 1.926, 0.149, -0.300, -1.200, -0.400]
home:
  position: [0, 0, -0.33]
  euler: [0, 0, 0]
