description: an unknown Euler convention
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'euler: xyz'
    - 'euler: SECRETtoken_9f8e7d6c5b4a'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: 'euler: expected one of'
