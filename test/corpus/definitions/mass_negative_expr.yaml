description: a negative mass expression
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: -rp'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: must be > 0
