description: deeply nested flow mappings
kind: definition
input:
  generate:
    prefix: 'a: '
    repeat: '{a: '
    times: 5000
expect:
  error: DefinitionError
  exit: 2
  match: nested more than
