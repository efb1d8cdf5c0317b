description: velocity 1e200 in the regressor
robot: delta
entry: regressor
input:
  position: home
  quaternion_xyzw: [0, 0, 0, 1]
  linear_velocity: [1.0e+200, 0, 0]
expect: {error: StateError}
