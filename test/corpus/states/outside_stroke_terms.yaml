description: dynamics_terms at z = 5 m
robot: 6UPS
entry: dynamics_terms
input:
  position: [0, 0, 5.0]
  quaternion_xyzw: [0, 0, 0, 1]
expect: {error: OutsideLimitsError}
