description: 1e200*1e200
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: 1e200*1e200'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: evaluates to inf
