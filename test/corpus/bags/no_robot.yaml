description: no pkm_dynamics metadata
kind: bag
input:
  recipe:
    from: 3RRR
    info: drop
  options: {}
expect:
  error: BagError
  match: no pkm_dynamics metadata
  exit: 2
