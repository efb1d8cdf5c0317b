description: delta 3 m below home
robot: delta
entry: inverse_dynamics
input:
  position: [0, 0, -3.55]
  quaternion_xyzw: [0, 0, 0, 1]
expect: {error: IKError}
