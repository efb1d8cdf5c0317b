description: an undefined alias
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'rp: 0.15'
    - 'rp: *SECRETtoken_9f8e7d6c5b4a'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: not valid YAML
