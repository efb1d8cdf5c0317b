description: delta at a far pose (home mode)
robot: delta
entry: inverse_dynamics
input:
  position: [0.346, -0.277, -0.286]
  quaternion_xyzw: [0, 0, 0, 1]
expect: {error: null}
