description: 3RRR regressor
robot: 3RRR
entry: regressor
input:
  position: [0.01, 0, 0]
  quaternion_xyzw: [0, 0, 0, 1]
  angular_velocity: [0, 0, 0.3]
expect: {error: null}
