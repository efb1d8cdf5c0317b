description: 6UPS at home at rest
robot: 6UPS
entry: inverse_dynamics
input:
  position: [0, 0, 0.6]
  quaternion_xyzw: [0, 0, 0, 1]
expect: {error: null}
