# Planar 3-RPR (2T1R). Leg MDH rows: Job 2018, Table 5.2 (right part, modified DH), used literally:
# q1 revolute about the base z axis, q2 the active prismatic joint along z2 (alpha = pi/2 turns the
# slide axis into the plane), q3 the passive revolute coupling joint (alpha = pi/2 turns its axis
# back normal to the plane). Job 2018 gives no dimensions or masses; these are our own choice:
# - base and platform radii as in 3RRR.yaml (rb = 0.6 m, rp = 0.15 m); the platform triangle is
#   turned by 60 deg against the base triangle so that the legs do not all pass through the centre
#   at home (that would be a rotational singularity); leg length at home 0.54 m;
# - body 1: actuator cylinder (1.5 kg, 0.4 m long, CoM 0.15 m out along the slide axis, which is
#   -y1 in frame 1); body 2: piston rod (0.6 kg, 0.4 m, frame 2 sits at the coupling point, its
#   CoM 0.2 m back along -z2); slender-rod inertias m*l^2/12 transversally, small about the axis;
# - platform as in 3RRR.yaml.
name: 3RPR
description: Planar 3-RPR (2T1R), leg MDH per Job 2018, Table 5.2, active prismatic q2
platform_dof: [x, y, rz]
euler: xyz
gravity: [0, 0, -9.81]
constants:
  rb: 0.60
  rp: 0.15
chain:
  - {type: R}                      # q1
  - {type: P, alpha: pi/2}         # q2, active
  - {type: R, alpha: pi/2}         # q3: coupling joint
coupling_joint: 3
links:
  - {mass: 1.5, com: [0, -0.15, 0], inertia: [0.020, 0.0008, 0.020, 0, 0, 0]}
  - {mass: 0.6, com: [0, 0, -0.20], inertia: [0.008, 0.008, 0.0002, 0, 0, 0]}
platform:
  mass: 2.5
  com: [0, 0, 0]
  inertia: [0.02, 0.02, 0.04, 0, 0, 0]
legs:
  - base: {position: [rb, 0, 0], euler: [0, 0, 0]}
    coupling: ["rp*cos(pi/3)", "rp*sin(pi/3)", 0]
    active_joint: 2
    ik_seed: [-1.81, 0.54]
  - base: {position: ["rb*cos(2*pi/3)", "rb*sin(2*pi/3)", 0], euler: [0, 0, "2*pi/3"]}
    coupling: ["rp*cos(pi)", "rp*sin(pi)", 0]
    active_joint: 2
    ik_seed: [-1.81, 0.54]
  - base: {position: ["rb*cos(4*pi/3)", "rb*sin(4*pi/3)", 0], euler: [0, 0, "4*pi/3"]}
    coupling: ["rp*cos(5*pi/3)", "rp*sin(5*pi/3)", 0]
    active_joint: 2
    ik_seed: [-1.81, 0.54]
home:
  position: [0, 0, 0]
  euler: [0, 0, 0]
