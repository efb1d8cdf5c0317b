description: 'expression: unicode name'
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: "\u00e9\u00e9"'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: unknown name
