description: 4PRRR dynamics terms near home
robot: 4PRRR
entry: dynamics_terms
input:
  position: home
  quaternion_xyzw: [0, 0, 0, 1]
  linear_velocity: [0.1, 0, 0]
expect: {error: null}
