description: '6UPS at z = 0.3 m: leg stroke below its limit'
robot: 6UPS
entry: into
input:
  position: [0, 0, 0.3]
  quaternion_xyzw: [0, 0, 0, 1]
expect: {error: OutsideLimitsError}
