description: 6UPS off home with every term active
robot: 6UPS
entry: inverse_dynamics
input:
  position: [0.01, -0.01, 0.62]
  quaternion_xyzw: [0.03, -0.02, 0.04, 0.9985489472229191]
  linear_velocity: [0.1, 0.2, 0.3]
  angular_velocity: [0.3, -0.2, 0.1]
  linear_acceleration: [1, 2, 3]
  angular_acceleration: [-1, 2, -3]
expect: {error: null}
