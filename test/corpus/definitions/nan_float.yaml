description: .nan mass
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: .nan'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: not a finite number
