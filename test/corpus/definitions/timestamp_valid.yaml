description: 2001-12-14 as the name
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'name: 3RRR'
    - 'name: 2001-12-14 21:59:43.10'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: name
