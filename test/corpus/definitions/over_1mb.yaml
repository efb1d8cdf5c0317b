description: a file over 1 MB
kind: definition
input:
  generate:
    prefix: 'name: x

      description: '
    repeat: SECRETtoken_9f8e7d6c5b4a
    times: 50000
expect:
  error: DefinitionError
  exit: 2
  match: too large
