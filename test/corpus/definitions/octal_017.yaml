description: 017 is not 15 (YAML 1.1 octal)
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'coupling_joint: 3'
    - 'coupling_joint: 03'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: expected an integer
