description: position with two numbers
robot: delta
entry: into
input:
  position: [0, 0]
  quaternion_xyzw: [0, 0, 0, 1]
expect: {error: StateError}
