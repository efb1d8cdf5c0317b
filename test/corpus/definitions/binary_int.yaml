description: 0b11 as coupling joint
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'coupling_joint: 3'
    - 'coupling_joint: 0b11'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: expected an integer
