description: a 5000-character key
kind: definition
input:
  generate:
    prefix: ''
    repeat: kSECRETtoken_9f8e7d6c5b4a
    times: 200
    suffix: ': 1

      '
expect:
  error: DefinitionError
  exit: 2
  match: not valid YAML
