# Asymmetric planar PKM (2T1R): an RRR leg (the shared chain), a PRR leg and an RPR leg, each with
# its own chain, links and actuation. Full inertias and 3-D centres of mass everywhere, so that
# every DynPar 2 parameter of every leg enters the dynamics.
name: asym_3RRR_PRR_RPR
description: Asymmetric planar 2T1R PKM with an RRR, a PRR and an RPR leg (per-leg chain and links)
platform_dof: [x, y, rz]
euler: xyz
gravity: [0, 0, -9.81]
constants:
  l1: 0.40
  l2: 0.35
  lp: 0.50
  rb: 0.60
  rp: 0.15
chain:                                # the shared chain: the RRR leg
  - {type: R}                         # q1, active
  - {type: R, d: l1}                  # q2
  - {type: R, d: l2}                  # q3: coupling joint
coupling_joint: 3
links:
  - {mass: 1.2, com: [0.20, 0.011, -0.007],
     inertia: [0.00105, 0.0201, 0.0203, 0.0004, -0.0002, 0.0001]}
  - {mass: 0.9, com: [0.17, -0.008, 0.012],
     inertia: [0.00095, 0.0121, 0.0119, -0.0003, 0.00015, -0.0001]}
platform:
  mass: 2.5
  com: [0.006, -0.004, 0.012]
  inertia: [0.0213, 0.0228, 0.0402, -0.0007, -0.0005, -0.0006]
legs:
  - base: {position: [rb, 0, 0], euler: [0, 0, 0]}
    coupling: [rp, 0, 0]
    active_joint: 1
    ik_seed: [2.3, 1.86]
  - base: {position: ["rb*cos(2*pi/3)", "rb*sin(2*pi/3)", 0], euler: [0, 0, "2*pi/3"]}
    coupling: ["rp*cos(2*pi/3)", "rp*sin(2*pi/3)", 0]
    active_joint: 1
    ik_seed: [0.218, -2.691]
    chain:                            # PRR: active carriage along y of A_2
      - {type: P, alpha: -pi/2}
      - {type: R, alpha: pi/2}
      - {type: R, d: lp}
    links:
      - {mass: 0.8, com: [0.012, -0.006, 0.018],
         inertia: [0.00042792, 0.00081868, 0.00090006, -8.143e-05, -4.638e-05, -2.04e-05]}
      - {mass: 0.6, com: [0.22, 0.008, -0.011],
         inertia: [0.00020876, 0.01006572, 0.01014553, 0.00079464, 0.00049896, -5.415e-05]}
  - base: {position: ["rb*cos(4*pi/3)", "rb*sin(4*pi/3)", 0], euler: [0, 0, "4*pi/3"]}
    coupling: ["rp*cos(4*pi/3)", "rp*sin(4*pi/3)", 0]
    active_joint: 2
    ik_seed: [-1.571, 0.45]
    chain:                            # RPR: active prismatic q2
      - {type: R}
      - {type: P, alpha: pi/2}
      - {type: R, alpha: pi/2}
    links:
      - {mass: 1.5, com: [0.013, -0.15, 0.009],
         inertia: [0.0201, 0.00085, 0.0199, 0.0002, -0.0001, 0.0003]}
      - {mass: 0.6, com: [0.007, -0.012, -0.20],
         inertia: [0.0081, 0.0080, 0.00032, -0.0001, 0.00012, 0.00008]}
home:
  position: [0, 0, 0]
  euler: [0, 0, 0]
