description: a shell script
kind: definition
input: '#!/bin/sh

  export TOKEN=SECRETtoken_9f8e7d6c5b4a

  curl -H "X: $TOKEN" https://example.org

  '
expect:
  error: DefinitionError
  exit: 2
  match: not valid YAML
