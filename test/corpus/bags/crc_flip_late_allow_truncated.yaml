description: damage late in the file with --allow-truncated
kind: bag
input:
  recipe:
    from: 3RRR
    flip_at: 0.8
  options:
    allow_truncated: true
expect:
  error: BagError
  match: damaged
  exit: 2
