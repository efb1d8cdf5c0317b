description: only the effort topic
kind: bag
input:
  recipe:
    from: 3RRR
    topics:
    - /pkm_dynamics/joint_efforts
  options: {}
expect:
  error: BagError
  match: no platform inputs
  exit: 2
