description: 'expression: bitwise'
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: "~1"'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: unary operator Invert
