description: a constant that is an expression
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'rp: 0.15'
    - 'rp: l1/2'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: constants are named numbers
