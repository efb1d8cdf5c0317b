description: quaternion norm 1 + 5e-7 is normalised
robot: 6UPS
entry: inverse_dynamics
input:
  position: [0, 0, 0.6]
  quaternion_xyzw: [0, 0, 0, 1.0000005]
expect: {error: null}
