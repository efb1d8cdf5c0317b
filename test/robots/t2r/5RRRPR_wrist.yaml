# 5-RRRPR 3T2R platform with actuated wrist joints and offset axes, a test robot outside
# config/robots (the leg of test/robots/t2r/5RRRPR.yaml made another leg). Every leg: a planar R-R
# arm whose axes are parallel to the base y axis (q1, q2; q2 offset along its axis by o1), then the
# actuated revolute joint q3 perpendicular to them (offset along its axis by o2), a passive prismatic
# strut q4 perpendicular to q3, and the coupling joint q5 parallel to q3, fixed to the platform
# (coupling_euler). The leg's rotation axes span the directions a = y0 (q1, q2) and c = x_P (q3, q5),
# so its one constraint is the couple a x c: all five legs impose it, which leaves x, y, z and the
# two tilts of the tool axis z_P free and makes the rotation about the tool axis dependent. (An
# actuator at q1 or q2 would leave the platform uncontrolled: their actuation wrenches are forces
# along x_P in every leg.) The offsets o1, o2 move the bodies' frames along the joint axes, which
# regroups the base parameters differently from 5RRRPR.yaml.
# Dimensions and masses: our choice (bench-top size); every inertia is a full tensor, every CoM off
# the body axes in all three directions.
name: RRRPR5_wrist_t2r
description: 5-RRRPR 3T2R platform, actuated wrist revolutes, offset axes, the torsion about the tool axis fixed by the legs
platform_dof: [x, y, z, rx, ry]
euler: yxz
gravity: [0, 0, -9.81]
constants:
  l1: 0.27
  l2: 0.16
  o1: 0.035                      # q2 along its axis from q1's frame
  o2: 0.045                      # q3 along its axis from q2's frame
  rb: 0.30
  rp: 0.15
  e1: 0.19                       # x offsets of the base points from their coupling points
  e2: 0.12
  e3: 0.22
  e4: 0.15
  e5: 0.17
  t0: 0.45                       # angle of leg 1 on the platform circle
chain:
  - {type: R}                            # q1, axis parallel to the base y axis
  - {type: R, d: l1, r: o1}              # q2, parallel to q1 (the arm's elbow)
  - {type: R, alpha: "-pi/2", d: l2, r: o2}   # q3, the actuated wrist, perpendicular to q2
  - {type: P, alpha: pi/2}               # q4, the passive strut, perpendicular to q3
  - {type: R, alpha: "-pi/2"}            # q5, parallel to q3: coupling joint, fixed to the platform
coupling_joint: 5
links:
  - {mass: 0.40, com: [0.13, 0.008, -0.005],
     inertia: [0.00011, 0.0031, 0.0032, -0.00004, 0.00003, -0.000005]}
  - {mass: 0.28, com: [0.08, -0.005, 0.007],
     inertia: [0.00005, 0.00058, 0.00060, 0.000012, -0.000009, 0.000004]}
  - {mass: 0.50, com: [0.006, -0.07, 0.004],
     inertia: [0.0017, 0.00014, 0.0016, 0.00006, -0.00003, 0.00005]}
  - {mass: 0.26, com: [-0.004, 0.003, -0.09],
     inertia: [0.0011, 0.0010, 0.00013, -0.000012, 0.000025, -0.000018]}
platform:
  mass: 1.3
  com: [-0.007, 0.005, 0.010]
  inertia: [0.0052, 0.0057, 0.0093, 0.00015, -0.00021, 0.00011]
legs:
  - base: {position: ["rp*cos(t0) + e1", "rb*sin(t0)", 0], euler: [0, "-pi/2", 0]}
    coupling: ["rp*cos(t0)", "rp*sin(t0)", 0]
    coupling_euler: ["pi/2", 0, pi]
    active_joint: 3
    ik_seed: [-2.627, 1.056, 1.868, 0.342, -1.868]
  - base: {position: ["rp*cos(t0 + 2*pi/5) + e2", "rb*sin(t0 + 2*pi/5)", 0], euler: [0, "-pi/2", 0]}
    coupling: ["rp*cos(t0 + 2*pi/5)", "rp*sin(t0 + 2*pi/5)", 0]
    coupling_euler: ["pi/2", 0, pi]
    active_joint: 3
    ik_seed: [-2.228, 0.657, 2.211, 0.307, -2.211]
  - base: {position: ["rp*cos(t0 + 4*pi/5) - e3", "rb*sin(t0 + 4*pi/5)", 0], euler: [0, "-pi/2", 0]}
    coupling: ["rp*cos(t0 + 4*pi/5)", "rp*sin(t0 + 4*pi/5)", 0]
    coupling_euler: ["pi/2", 0, pi]
    active_joint: 3
    ik_seed: [-0.866, -0.705, 1.808, 0.262, -1.808]
  - base: {position: ["rp*cos(t0 + 6*pi/5) - e4", "rb*sin(t0 + 6*pi/5)", 0], euler: [0, "-pi/2", 0]}
    coupling: ["rp*cos(t0 + 6*pi/5)", "rp*sin(t0 + 6*pi/5)", 0]
    coupling_euler: ["pi/2", 0, pi]
    active_joint: 3
    ik_seed: [-1.171, -0.399, 1.140, 0.233, -1.140]
  - base: {position: ["rp*cos(t0 + 8*pi/5) + e5", "rb*sin(t0 + 8*pi/5)", 0], euler: [0, "-pi/2", 0]}
    coupling: ["rp*cos(t0 + 8*pi/5)", "rp*sin(t0 + 8*pi/5)", 0]
    coupling_euler: ["pi/2", 0, pi]
    active_joint: 3
    ik_seed: [-2.492, 0.921, 1.329, 0.306, -1.329]
home:
  position: [0.0, 0.0, 0.62]
  euler: [0, 0, 0]
