description: 'expression: keyword arg'
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: "sin(x=1)"'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: keyword arguments
