description: 300 000 small scalars
kind: definition
input:
  generate:
    prefix: 'a: ['
    repeat: 1,
    times: 100000
    suffix: '1]

      '
expect:
  error: DefinitionError
  exit: 2
  match: more than 5000 YAML nodes
