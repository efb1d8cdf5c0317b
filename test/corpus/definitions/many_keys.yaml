description: 40 000 keys
kind: definition
input:
  generate:
    prefix: ''
    repeat: '? k

      '
    times: 10000
expect:
  error: DefinitionError
  exit: 2
  match: more than 5000
