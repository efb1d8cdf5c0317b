description: no as euler
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'euler: xyz'
    - 'euler: no'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: euler
