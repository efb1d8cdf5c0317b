description: NaN in the position
robot: 3RRR
entry: inverse_dynamics
input:
  position: [.nan, 0, 0]
  quaternion_xyzw: [0, 0, 0, 1]
expect: {error: StateError}
