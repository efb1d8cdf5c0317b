description: coupling_joint true
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'coupling_joint: 3'
    - 'coupling_joint: true'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: expected an integer
