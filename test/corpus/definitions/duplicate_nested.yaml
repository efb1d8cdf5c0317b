description: duplicate nested keys
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - "  mass: 2.5\n  mass: 2.6"
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: duplicate key
