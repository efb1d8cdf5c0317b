description: 3RRR with z != 0
robot: 3RRR
entry: inverse_dynamics
input:
  position: [0, 0, 0.01]
  quaternion_xyzw: [0, 0, 0, 1]
expect: {error: StateError}
