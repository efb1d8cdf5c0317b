description: '6UPS at z = 5 m: leg stroke above its limit'
robot: 6UPS
entry: inverse_dynamics
input:
  position: [0, 0, 5.0]
  quaternion_xyzw: [0, 0, 0, 1]
expect: {error: OutsideLimitsError}
