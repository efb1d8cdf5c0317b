description: CRC damage with --allow-truncated
kind: bag
input:
  recipe:
    from: 3RRR
    flip_at: 0.5
  options:
    allow_truncated: true
expect:
  error: BagError
  match: damaged
  exit: 2
smoke: true
