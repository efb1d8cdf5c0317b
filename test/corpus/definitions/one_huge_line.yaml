description: a 360 kB single line (below the size limit)
kind: definition
input:
  generate:
    prefix: ''
    repeat: SECRETtoken_9f8e7d6c5b4a
    times: 15000
expect:
  error: DefinitionError
  exit: 2
  match: expected a mapping
