description: name is a list
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'name: 3RRR'
    - 'name: [SECRETtoken_9f8e7d6c5b4a]'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: 'name: expected'
