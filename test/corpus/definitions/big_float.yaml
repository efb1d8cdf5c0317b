description: 1e999 mass
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: 1e999'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: not a finite number
