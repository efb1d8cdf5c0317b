description: eval with a definition over 1 MB
kind: cli
input:
  args:
  - eval
  - '{big.yaml}'
  files:
    big.yaml:
      generate:
        prefix: 'name: x

          #'
        repeat: SECRETtoken_9f8e7d6c5b4a
        times: 50000
expect:
  error: DefinitionError
  exit: 2
  match: too large
