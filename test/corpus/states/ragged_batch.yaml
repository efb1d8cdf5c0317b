description: 6UPS batch whose second position has two numbers (a ragged list, not an array)
robot: 6UPS
entry: batch
input:
  position:
  - [0, 0, 0.6]
  - [0, 0]
  quaternion_xyzw:
  - [0, 0, 0, 1]
  - [0, 0, 0, 1]
expect: {error: StateError}
