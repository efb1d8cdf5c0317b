description: a planar home rotating about x
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  euler: [0, 0, 0]'
    - '  euler: [0.2, 0, 0]'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: home.euler
