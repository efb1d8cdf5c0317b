description: one state of a batch with acceleration 1e308
robot: 3RRR
entry: batch
input:
  position:
  - [0, 0, 0]
  - [0.01, 0, 0]
  quaternion_xyzw:
  - &id001 [0, 0, 0, 1]
  - *id001
  linear_acceleration:
  - [0, 0, 0]
  - [1.0e+308, 0, 0]
expect: {error: StateError}
