description: a number
kind: definition
input: '123456789012

  '
expect:
  error: DefinitionError
  exit: 2
  match: expected a mapping
