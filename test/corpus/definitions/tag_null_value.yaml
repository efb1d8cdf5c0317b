description: '!!null on a value'
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'l1: 0.40'
    - 'l1: !!null 0.4'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: is not null
