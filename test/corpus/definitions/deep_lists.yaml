description: 50 000 nested lists (alias-free)
kind: definition
input:
  generate:
    prefix: 'a: '
    repeat: '['
    times: 50000
expect:
  error: DefinitionError
  exit: 2
  match: nested more than
