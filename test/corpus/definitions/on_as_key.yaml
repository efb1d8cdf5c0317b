description: on is a string key
kind: definition
input:
  robot: 3RRR
  replace: []
  append: 'on: 1

    '
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: unknown key
