description: a log without the hash keys
kind: bag
input:
  recipe:
    from: 3RRR
    info:
      definition_sha256: null
      values_sha256: null
  options: {}
expect:
  error: BagError
  match: records no definition_sha256
  exit: 2
smoke: true
