description: one byte flipped in a chunk
kind: bag
input:
  recipe:
    from: 3RRR
    flip_at: 0.5
  options: {}
expect:
  error: BagError
  match: damaged
  exit: 2
smoke: true
