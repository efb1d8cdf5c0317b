description: MCAP magic then random bytes
kind: bag
input:
  recipe:
    bytes_after_magic: 3000
  options: {}
expect:
  error: BagError
  match: damaged
  exit: 2
