description: 6UPS batch with one state at z = 5 m
robot: 6UPS
entry: batch
input:
  position:
  - [0, 0, 0.6]
  - [0, 0, 5.0]
  quaternion_xyzw:
  - &id001 [0, 0, 0, 1]
  - *id001
expect: {error: OutsideLimitsError}
