description: 'position 1e308: the IK residual overflows'
robot: 6UPS
entry: inverse_dynamics
input:
  position: [1.0e+308, 0, 0.6]
  quaternion_xyzw: [0, 0, 0, 1]
expect: {error: StateError}
