description: a chain row that is a string
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  - {type: R, d: l1}'
    - '  - SECRETtoken_9f8e7d6c5b4a'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: 'chain[1]: expected a mapping'
