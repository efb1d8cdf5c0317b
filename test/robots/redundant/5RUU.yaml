# 5-RUU Schönflies robot (3T1R) with actuation redundancy and full-frame legs: the four RUU legs
# of test/robots/full_frame/4RUU.yaml plus a fifth actuated RUU leg at 45 deg, five actuators for
# four DOF (test robot outside config/robots). Each leg (the RUU 3T1R limb of Kong & Gosselin's
# type synthesis): an active revolute joint with a vertical axis, a universal joint at the crank end (q2 vertical, parallel to
# q1; q3 horizontal), one rod, and a universal joint at the platform (q4 parallel to q3, q5
# vertical). All joint axes of a leg stay in one vertical plane, so the leg's constraint couple is
# horizontal: the legs keep the platform from tilting and leave x, y, z and rz free. The last
# frame (q5) is fixed to the platform (coupling_euler), so 4 joints move before the coupling joint
# and the universal-joint crosses carry mass (bodies 2 and 4).
# Dimensions and masses: our choice (bench-top size; aluminium crank and rod, steel crosses);
# every inertia is the principal one of that body rotated by small angles (full tensors), every
# CoM is off the body axes in all three directions.
name: redundant_5RUU
description: 5-RUU Schönflies robot (3T1R), five actuated full-frame legs for four DOF (actuation redundancy)
platform_dof: [x, y, z, rz]
euler: zyx
gravity: [0, 0, -9.81]
constants:
  l1: 0.25
  l2: 0.30
  rb: 0.35
  rp: 0.10
  tp: 0.06                          # tangential offset of B_i: +tp on legs 1, 3, -tp on legs 2, 4
chain:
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
  - base: {position: [0, rb, 0], euler: ["pi/2", 0, 0]}
    coupling: [tp, rp, 0]
    coupling_euler: ["pi/2", 0, 0]
    active_joint: 1
    ik_seed: [4.05, -2.03, -0.73, 0.73, -1.97]
  - base: {position: ["-rb", 0, 0], euler: [pi, 0, 0]}
    coupling: ["-rp", "-tp", 0]
    coupling_euler: [pi, 0, 0]
    active_joint: 1
    ik_seed: [4.05, -2.03, -0.73, 0.73, -1.97]
  - base: {position: [0, "-rb", 0], euler: ["3*pi/2", 0, 0]}
    coupling: ["-tp", "-rp", 0]
    coupling_euler: ["3*pi/2", 0, 0]
    active_joint: 1
    ik_seed: [4.05, -2.03, -0.73, 0.73, -1.97]
  - base: {position: ["rb*cos(pi/4)", "rb*sin(pi/4)", 0], euler: ["pi/4", 0, 0]}
    coupling: ["rp*cos(pi/4) - tp*sin(pi/4)", "rp*sin(pi/4) + tp*cos(pi/4)", 0]
    coupling_euler: ["pi/4", 0, 0]
    active_joint: 1
    actuator_weights: 2.5             # this motor counts 2.5 times in tau_a^T W tau_a
    ik_seed: [4.05, -2.03, -0.73, 0.73, -1.97]
home:
  position: [0.01, -0.005, -0.20]
  euler: [0.05, 0, 0]
