description: a forged values hash
kind: bag
input:
  recipe:
    from: 3RRR
    info:
      values_sha256: '0000000000000000000000000000000000000000000000000000000000000000'
  options: {}
expect:
  error: BagError
  match: values sha256
  exit: 2
