description: an empty file
kind: bag
input:
  recipe:
    bytes: ''
  options: {}
expect:
  error: BagError
  match: empty file
  exit: 2
