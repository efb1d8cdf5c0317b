description: 10**10**10
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: 10**10**10'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: too large
