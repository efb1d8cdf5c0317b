description: info of a 2 MB single line
kind: cli
input:
  args:
  - info
  - '{huge.yaml}'
  files:
    huge.yaml:
      generate:
        prefix: 'x: '
        repeat: SECRETtoken_9f8e7d6c5b4a
        times: 90000
expect:
  error: DefinitionError
  exit: 2
  match: too large
smoke: true
