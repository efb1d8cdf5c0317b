description: 'angular velocity 1e200: c overflows in dynamics_terms'
robot: 6UPS
entry: dynamics_terms
input:
  position: [0, 0, 0.6]
  quaternion_xyzw: [0, 0, 0, 1]
  angular_velocity: [1.0e+200, 0, 0]
expect: {error: StateError}
