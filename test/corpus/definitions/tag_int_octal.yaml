description: '!!int 017'
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'coupling_joint: 3'
    - 'coupling_joint: !!int 017'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: is not an integer
