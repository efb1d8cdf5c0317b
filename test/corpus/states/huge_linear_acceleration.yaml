description: 'linear_acceleration 1e308: the wrench overflows'
robot: 3RRR
entry: inverse_dynamics
input:
  position: [0.01, 0, 0]
  quaternion_xyzw: [0, 0, 0, 1]
  linear_acceleration: [1.0e+308, 0, 0]
expect: {error: StateError}
