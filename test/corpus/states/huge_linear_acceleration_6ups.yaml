description: 6UPS linear_acceleration 1e308
robot: 6UPS
entry: inverse_dynamics
input:
  position: [0, 0, 0.6]
  quaternion_xyzw: [0, 0, 0, 1]
  linear_acceleration: [1.0e+308, 0, 0]
expect: {error: StateError}
