# 6-UPS Stewart-Gough platform (3T3R), Job 2018, §5.1.5. Leg MDH rows: Job 2018, Table 5.5 (right part),
# used literally: q1/q2 the base universal joint, q3 the active prismatic leg, q4/q5/q6 the
# spherical coupling joint (massless; coupling point = origin of frame 4 = origin of frame 3).
# Base frames A_i: x up, y radially outward, z horizontal and tangent to the base circle. The
# universal joint's first axis z_A is therefore horizontal and about 77 deg away from the leg at
# home (the leg direction is (cos q1 sin q2, sin q1 sin q2, -cos q2) in A_i; q2 = 0 or pi would be
# the universal-joint singularity).
# Geometry: our choice, the usual semi-regular 6-6 arrangement of a bench-top hexapod: base joints
# on a circle rb = 0.5 m in pairs at 0/120/240 deg +- 15 deg, platform joints on rp = 0.3 m in pairs
# at 60/180/300 deg +- 15 deg, each leg connecting neighbouring pairs; home 0.6 m above the base
# (leg length 0.66 m). Job 2018 gives no dimensions.
# Stroke: housing and rod of 0.4 m each must overlap and the rod needs room to retract, so the
# leg length q3 (base to platform joint) is limited to [0.45, 0.80] m (home 0.66 m).
# Masses: universal-joint cross 0.05 kg; actuator housing 2.0 kg (0.4 m long, CoM 0.15 m from the
# base joint along the leg, which is -y2 in frame 2); piston rod 1.0 kg (0.4 m, frame 3 sits at the
# platform joint, CoM 0.2 m back along -z3); platform: 10 kg aluminium disc of radius 0.3 m
# (I = m r^2/4, m r^2/2) with its CoM 0.02 m above P.
name: 6UPS
description: 6-UPS Stewart-Gough platform (3T3R), leg MDH per Job 2018, Table 5.5, active prismatic q3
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
  - {mass: 0.05, com: [0, 0, 0], inertia: [0.000005, 0.000005, 0.000008, 0, 0, 0]}
  - {mass: 2.0, com: [0, -0.15, 0], inertia: [0.0267, 0.0020, 0.0267, 0, 0, 0]}
  - {mass: 1.0, com: [0, 0, -0.20], inertia: [0.0133, 0.0133, 0.0005, 0, 0, 0]}
platform:
  mass: 10.0
  com: [0, 0, 0.02]
  inertia: [0.225, 0.225, 0.45, 0, 0, 0]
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
home:
  position: [0, 0, 0.6]
  euler: [0, 0, 0]
