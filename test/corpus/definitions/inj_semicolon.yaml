description: 'expression: semicolon'
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: "1; 2"'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: not a valid expression
