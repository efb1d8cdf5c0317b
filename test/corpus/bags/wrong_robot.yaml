description: the recorded robot is another one
kind: bag
input:
  recipe:
    from: 3RRR
  options:
    robot: 6UPS
expect:
  error: BagError
  match: refusing to compare
  exit: 2
