description: 0x3 as an integer key
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'coupling_joint: 3'
    - 'coupling_joint: 0x3'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: expected an integer
