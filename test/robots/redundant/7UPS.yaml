# 7-UPS (3T3R) with actuation redundancy: the legs of the 6-UPS product robot (Job 2018, Table 5.5)
# plus a seventh leg between the base at 180 deg and the platform at 150 deg (radius 0.25 m) that
# actuates two joints, the universal joint's q2 and the prismatic stroke q3: eight actuators for six
# DOF. Test robot (not a product robot): full inertia tensors and CoMs off every axis; leg 7's
# actuators carry weights (its tilt motor counts four times in tau_a^T W tau_a).
name: redundant_7UPS
platform_dof: [x, y, z, rx, ry, rz]
euler: xyz
gravity: [0, 0, -9.81]
constants:
  rb: 0.50
  rp: 0.30
chain:
  - {type: R}                       # q1 \ base universal joint
  - {type: R, alpha: pi/2}          # q2 /
  - {type: P, alpha: pi/2, limits: [0.45, 0.80]}   # q3, active prismatic; stroke limits (see above)
  - {type: R}                       # q4: coupling joint \
  - {type: R, alpha: pi/2}          # q5                  | spherical
  - {type: R, alpha: pi/2}          # q6                 /
coupling_joint: 4
links:
  - {mass: 0.05, com: [0.004, -0.003, 0.002], inertia: [0.000006, 0.000005, 0.000008, 0.0000004, -0.0000003, 0.0000002]}
  - {mass: 2.0, com: [0.006, -0.15, 0.004], inertia: [0.0267, 0.0030, 0.0262, 0.0004, -0.0003, 0.0005]}
  - {mass: 1.0, com: [0.003, -0.005, -0.20], inertia: [0.0133, 0.0128, 0.0009, -0.0002, 0.0003, 0.0001]}
platform:
  mass: 10.0
  com: [0.012, -0.008, 0.02]
  inertia: [0.226, 0.221, 0.44, 0.004, -0.003, 0.002]
legs:
  - base: {position: ["rb*cos(-pi/12)", "rb*sin(-pi/12)", 0], euler: ["-pi/2", "pi/12", "-pi/2"]}
    coupling: ["rp*cos(-pi/4)", "rp*sin(-pi/4)", 0]
    active_joint: 3
    ik_seed: [-0.38, 1.34, 0.66]
  - base: {position: ["rb*cos(pi/12)", "rb*sin(pi/12)", 0], euler: ["-pi/2", "-pi/12", "-pi/2"]}
    coupling: ["rp*cos(pi/4)", "rp*sin(pi/4)", 0]
    active_joint: 3
    ik_seed: [-0.38, 1.80, 0.66]
  - base: {position: ["rb*cos(7*pi/12)", "rb*sin(7*pi/12)", 0], euler: ["-pi/2", "-7*pi/12", "-pi/2"]}
    coupling: ["rp*cos(5*pi/12)", "rp*sin(5*pi/12)", 0]
    active_joint: 3
    ik_seed: [-0.38, 1.34, 0.66]
  - base: {position: ["rb*cos(3*pi/4)", "rb*sin(3*pi/4)", 0], euler: ["-pi/2", "-3*pi/4", "-pi/2"]}
    coupling: ["rp*cos(11*pi/12)", "rp*sin(11*pi/12)", 0]
    active_joint: 3
    ik_seed: [-0.38, 1.80, 0.66]
  - base: {position: ["rb*cos(5*pi/4)", "rb*sin(5*pi/4)", 0], euler: ["-pi/2", "-5*pi/4", "-pi/2"]}
    coupling: ["rp*cos(13*pi/12)", "rp*sin(13*pi/12)", 0]
    active_joint: 3
    ik_seed: [-0.38, 1.34, 0.66]
  - base: {position: ["rb*cos(17*pi/12)", "rb*sin(17*pi/12)", 0], euler: ["-pi/2", "-17*pi/12", "-pi/2"]}
    coupling: ["rp*cos(19*pi/12)", "rp*sin(19*pi/12)", 0]
    active_joint: 3
    ik_seed: [-0.38, 1.80, 0.66]
  - base: {position: ["rb*cos(pi)", "rb*sin(pi)", 0], euler: ["-pi/2", "-pi", "-pi/2"]}
    coupling: ["0.25*cos(5*pi/6)", "0.25*sin(5*pi/6)", 0]
    active_joint: [2, 3]                      # two active joints: a motor on the universal joint's q2 and the stroke q3
    actuator_name: [leg7_tilt, leg7_stroke]
    actuator_weights: [4.0, 1.0]
    ik_seed: [-0.44, 1.38, 0.675]
home:
  position: [0, 0, 0.6]
  euler: [0, 0, 0]
