description: duplicate top-level keys
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'coupling_joint: 3'
    - 'coupling_joint: 3

      coupling_joint: 3'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: duplicate key at line
