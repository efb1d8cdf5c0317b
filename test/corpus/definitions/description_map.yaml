description: description is a mapping
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'description: Planar 3-RRR (2T1R), leg MDH per Job 2018, Table 5.1'
    - 'description: {a: SECRETtoken_9f8e7d6c5b4a}'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: 'description: expected a string'
