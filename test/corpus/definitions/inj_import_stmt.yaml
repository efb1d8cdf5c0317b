description: 'expression: import stmt'
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: "import os"'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: not a valid expression
