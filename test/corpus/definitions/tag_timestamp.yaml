description: '!!timestamp 2001-13-45'
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'l1: 0.40'
    - 'l1: !!timestamp 2001-13-45'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: YAML tag not supported
