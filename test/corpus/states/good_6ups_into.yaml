description: 6UPS through inverse_dynamics_into
robot: 6UPS
entry: into
input:
  position: [0.0, 0.01, 0.58]
  quaternion_xyzw: [0, 0, 0, 1]
  linear_acceleration: [0, 0, 1]
expect: {error: null}
