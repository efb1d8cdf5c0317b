description: a mapping whose keys are secrets
kind: definition
input: 'SECRETtoken_9f8e7d6c5b4a: 1

  SECRETtoken_9f8e7d6c5b4ax: 2

  '
expect:
  error: DefinitionError
  exit: 2
  match: not a robot definition
