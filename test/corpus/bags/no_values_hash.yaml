description: a log without the values hash
kind: bag
input:
  recipe:
    from: 3RRR
    info:
      values_sha256: null
  options: {}
expect:
  error: BagError
  match: records no definition_sha256
  exit: 2
