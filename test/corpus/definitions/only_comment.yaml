description: only a comment
kind: definition
input: '# SECRETtoken_9f8e7d6c5b4a

  '
expect:
  error: DefinitionError
  exit: 2
  match: empty
