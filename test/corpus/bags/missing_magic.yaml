description: the closing magic missing
kind: bag
input:
  recipe:
    from: 3RRR
    drop_last: 8
  options: {}
expect:
  error: BagError
  match: truncated
  exit: 2
