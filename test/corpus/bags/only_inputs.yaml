description: only the input topic
kind: bag
input:
  recipe:
    from: 3RRR
    topics:
    - /platform/state
  options: {}
expect:
  error: BagError
  match: no efforts
  exit: 2
