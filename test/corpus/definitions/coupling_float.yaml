description: coupling_joint 3.0
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'coupling_joint: 3'
    - 'coupling_joint: 3.0'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: expected an integer
