description: a leading-zero mass
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: 017'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: leading zeros
