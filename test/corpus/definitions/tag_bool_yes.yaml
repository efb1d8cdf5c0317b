description: '!!bool yes'
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'euler: xyz'
    - 'euler: !!bool yes'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: is not true or false
