description: a robot name that is file text
kind: bag
input:
  recipe:
    from: 3RRR
    info:
      robot: ../../SECRETtoken_9f8e7d6c5b4a
  options: {}
expect:
  error: BagError
  match: not a robot name
  exit: 2
