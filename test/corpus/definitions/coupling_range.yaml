description: coupling_joint 9
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'coupling_joint: 3'
    - 'coupling_joint: 9'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: must be between 2
