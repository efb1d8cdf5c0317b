description: 3RPR batch of three states
robot: 3RPR
entry: batch
input:
  position:
  - [0, 0, 0]
  - [0.01, 0, 0]
  - [0.02, 0.01, 0]
  quaternion_xyzw:
  - &id001 [0, 0, 0, 1]
  - *id001
  - *id001
  linear_velocity:
  - &id002 [0.1, 0, 0]
  - *id002
  - *id002
expect: {error: null}
