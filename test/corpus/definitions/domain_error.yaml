description: acos(2)
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: acos(2)'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: math domain error
