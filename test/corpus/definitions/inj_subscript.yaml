description: 'expression: subscript'
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: "l1[0]"'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: subscript
