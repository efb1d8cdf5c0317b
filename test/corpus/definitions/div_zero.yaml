description: division by zero
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: 1/0'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: division by zero
