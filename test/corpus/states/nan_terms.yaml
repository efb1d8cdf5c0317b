description: NaN velocity in dynamics_terms
robot: delta
entry: dynamics_terms
input:
  position: home
  quaternion_xyzw: [0, 0, 0, 1]
  linear_velocity: [0, .nan, 0]
expect: {error: StateError}
