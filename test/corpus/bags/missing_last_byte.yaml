description: the last byte missing
kind: bag
input:
  recipe:
    from: 3RRR
    drop_last: 1
  options: {}
expect:
  error: BagError
  match: truncated
  exit: 2
smoke: true
