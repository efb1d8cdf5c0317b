description: velocity 1e160 (squared 1e320) through the stream call
robot: 6UPS
entry: into
input:
  position: [0, 0, 0.6]
  quaternion_xyzw: [0, 0, 0, 1]
  linear_velocity: [1.0e+160, 0, 0]
expect: {error: StateError}
