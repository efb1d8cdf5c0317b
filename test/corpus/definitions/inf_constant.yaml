description: .inf constant
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'rp: 0.15'
    - 'rp: .inf'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: finite number
