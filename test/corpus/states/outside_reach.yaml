description: 3RRR far outside the reach of leg 1
robot: 3RRR
entry: inverse_dynamics
input:
  position: [-1.0, 0, 0]
  quaternion_xyzw: [0, 0, 0, 1]
expect: {error: IKError}
