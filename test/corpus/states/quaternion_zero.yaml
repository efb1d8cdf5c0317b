description: zero quaternion
robot: 3RRR
entry: regressor
input:
  position: [0, 0, 0]
  quaternion_xyzw: [0, 0, 0, 0]
expect: {error: StateError}
