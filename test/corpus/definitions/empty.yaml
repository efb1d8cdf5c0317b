description: an empty file
kind: definition
input: ''
expect:
  error: DefinitionError
  exit: 2
  match: empty
