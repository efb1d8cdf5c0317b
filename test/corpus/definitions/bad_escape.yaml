description: bad escape in a double-quoted string
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'name: 3RRR'
    - 'name: "\qSECRETtoken_9f8e7d6c5b4a"'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: not valid YAML
