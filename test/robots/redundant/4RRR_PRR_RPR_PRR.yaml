# Asymmetric planar PKM (2T1R) with actuation redundancy: the RRR, PRR and RPR legs of
# test/robots/asymmetric/3RRR_PRR_RPR.yaml plus a fourth leg at 300 deg, a PRR chain (the leg
# structure of leg 2) with its own links and its revolute joint q2 actuated instead of the carriage:
# four actuators of three kinds of active joint for three DOF. Test robot (not a product robot):
# full inertias and 3-D centres of mass everywhere, so that every DynPar 2 parameter of every leg
# enters the dynamics.
name: redundant_4RRR_PRR_RPR_PRR
description: Asymmetric planar 2T1R PKM, RRR, PRR, RPR and PRR legs, four actuators for three DOF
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
  - base: {position: ["rb*cos(5*pi/3)", "rb*sin(5*pi/3)", 0], euler: [0, 0, "5*pi/3"]}
    coupling: ["rp*cos(5*pi/3)", "rp*sin(5*pi/3)", 0]
    active_joint: 2                   # the revolute joint after the carriage
    actuator_weights: 0.5
    ik_seed: [0.218, -2.691]
    chain:                            # PRR, as leg 2
      - {type: P, alpha: -pi/2}
      - {type: R, alpha: pi/2}
      - {type: R, d: lp}
    links:
      - {mass: 0.7, com: [-0.009, 0.007, 0.014],
         inertia: [0.00038, 0.00074, 0.00083, 6.1e-05, -3.9e-05, 2.7e-05]}
      - {mass: 0.55, com: [0.21, -0.006, 0.009],
         inertia: [0.00019, 0.0093, 0.0094, -0.00061, 0.00042, 4.8e-05]}
home:
  position: [0, 0, 0]
  euler: [0, 0, 0]
