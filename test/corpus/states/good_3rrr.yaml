description: 3RRR with twist and acceleration
robot: 3RRR
entry: inverse_dynamics
input:
  position: [0.01, -0.015, 0.0]
  quaternion_xyzw: [0, 0, 0.0399893, 0.9992001]
  linear_velocity: [0.2, -0.1, 0]
  angular_velocity: [0, 0, 0.5]
  linear_acceleration: [1.0, 0.5, 0]
  angular_acceleration: [0, 0, -2.0]
expect: {error: null}
