description: cut in half
kind: bag
input:
  recipe:
    from: 3RRR
    keep: 0.5
  options: {}
expect:
  error: BagError
  match: truncated
  exit: 2
