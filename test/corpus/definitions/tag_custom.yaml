description: a local tag
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'l1: 0.40'
    - 'l1: !SECRETtoken_9f8e7d6c5b4a 0.4'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: YAML tag not supported
