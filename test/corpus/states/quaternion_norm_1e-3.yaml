description: quaternion norm 1.001
robot: 6UPS
entry: inverse_dynamics
input:
  position: [0, 0, 0.6]
  quaternion_xyzw: [0, 0, 0, 1.001]
expect: {error: StateError}
