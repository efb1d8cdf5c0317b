# 5-RRRPR 3T2R platform (three translations and two tilts of the tool axis), a test robot outside
# config/robots. Every leg: a planar R-R arm whose axes are parallel to the base y axis (q1, q2),
# then a revolute joint q3 perpendicular to them, an actuated prismatic strut q4 perpendicular to
# q3, and the coupling joint q5 parallel to q3, fixed to the platform (coupling_euler). The leg's
# rotation axes span the directions a = y0 (q1, q2) and c = x_P (q3, q5), so its one constraint is
# the couple a x c: the platform's x axis stays perpendicular to the base's y axis. All five legs
# impose that same constraint, which leaves x, y, z and the two tilts of the tool axis z_P free and
# makes the rotation about the tool axis a function of them (R = Ry(b) Rx(a) for every reachable
# orientation): dependent and, relative to a tilt-only (tilt-and-torsion) orientation, not zero.
# Dimensions and masses: our choice (bench-top size; aluminium arms, steel strut); every inertia
# is a full tensor, every CoM off the body axes in all three directions.
name: RRRPR5_t2r
description: 5-RRRPR 3T2R platform, full-frame legs, the torsion about the tool axis fixed by the legs
platform_dof: [x, y, z, rx, ry]
euler: yxz
gravity: [0, 0, -9.81]
constants:
  l1: 0.30
  l2: 0.15
  rb: 0.30
  rp: 0.14
  e1: 0.21                       # x offsets of the base points from their coupling points (the arms' reach;
  e2: 0.13                       # different, so that the legs' actuation wrenches are independent)
  e3: 0.24
  e4: 0.16
  e5: 0.19
  t0: 0.3                        # angle of leg 1 on the platform circle
chain:
  - {type: R}                    # q1, axis parallel to the base y axis
  - {type: R, d: l1}             # q2, parallel to q1 (the arm's elbow)
  - {type: R, alpha: "-pi/2", d: l2}   # q3, perpendicular to q2
  - {type: P, alpha: pi/2}       # q4, the actuated strut, perpendicular to q3
  - {type: R, alpha: "-pi/2"}    # q5, parallel to q3: coupling joint, fixed to the platform
coupling_joint: 5
links:
  - {mass: 0.45, com: [0.14, 0.006, -0.004],
     inertia: [0.00012, 0.0036, 0.0037, -0.00003, 0.00002, -0.000004]}
  - {mass: 0.25, com: [0.07, -0.004, 0.005],
     inertia: [0.00004, 0.00051, 0.00052, 0.00001, -0.000008, 0.000003]}
  - {mass: 0.60, com: [0.004, -0.09, 0.003],
     inertia: [0.0021, 0.00012, 0.0020, 0.00005, -0.00002, 0.00004]}
  - {mass: 0.30, com: [-0.003, 0.002, -0.11],
     inertia: [0.0013, 0.0012, 0.00015, -0.00001, 0.00003, -0.00002]}
platform:
  mass: 1.6
  com: [0.006, -0.004, 0.012]
  inertia: [0.0061, 0.0066, 0.0102, -0.00017, 0.00024, -0.00009]
legs:
  - base: {position: ["rp*cos(t0) + e1", "rb*sin(t0)", 0], euler: [0, "-pi/2", 0]}
    coupling: ["rp*cos(t0)", "rp*sin(t0)", 0]
    coupling_euler: ["pi/2", 0, pi]
    active_joint: 4
    ik_seed: [-2.3462, 0.7754, 1.7348, 0.2896, -1.7348]
  - base: {position: ["rp*cos(t0 + 2*pi/5) + e2", "rb*sin(t0 + 2*pi/5)", 0], euler: [0, "-pi/2", 0]}
    coupling: ["rp*cos(t0 + 2*pi/5)", "rp*sin(t0 + 2*pi/5)", 0]
    coupling_euler: ["pi/2", 0, pi]
    active_joint: 4
    ik_seed: [-2.0190, 0.4482, 2.1793, 0.2799, -2.1793]
  - base: {position: ["rp*cos(t0 + 4*pi/5) - e3", "rb*sin(t0 + 4*pi/5)", 0], euler: [0, "-pi/2", 0]}
    coupling: ["rp*cos(t0 + 4*pi/5)", "rp*sin(t0 + 4*pi/5)", 0]
    coupling_euler: ["pi/2", 0, pi]
    active_joint: 4
    ik_seed: [-0.6435, -0.9273, 1.7306, 0.3241, -1.7306]
  - base: {position: ["rp*cos(t0 + 6*pi/5) - e4", "rb*sin(t0 + 6*pi/5)", 0], euler: [0, "-pi/2", 0]}
    coupling: ["rp*cos(t0 + 6*pi/5)", "rp*sin(t0 + 6*pi/5)", 0]
    coupling_euler: ["pi/2", 0, pi]
    active_joint: 4
    ik_seed: [-1.0083, -0.5625, 1.0911, 0.2776, -1.0911]
  - base: {position: ["rp*cos(t0 + 8*pi/5) + e5", "rb*sin(t0 + 8*pi/5)", 0], euler: [0, "-pi/2", 0]}
    coupling: ["rp*cos(t0 + 8*pi/5)", "rp*sin(t0 + 8*pi/5)", 0]
    coupling_euler: ["pi/2", 0, pi]
    active_joint: 4
    ik_seed: [-2.2566, 0.6859, 1.1166, 0.2981, -1.1166]
home:
  position: [0.0, 0.0, 0.65]
  euler: [0, 0, 0]
