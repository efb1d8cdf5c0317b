description: '!!float abc'
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'l1: 0.40'
    - 'l1: !!float abc'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: is not a number
