description: inf in the angular acceleration
robot: 6UPS
entry: into
input:
  position: [0, 0, 0.6]
  quaternion_xyzw: [0, 0, 0, 1]
  angular_acceleration: [0, .inf, 0]
expect: {error: StateError}
