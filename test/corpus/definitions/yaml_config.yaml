description: an unrelated YAML config
kind: definition
input: "server:\n  host: example.org\n  api_key: SECRETtoken_9f8e7d6c5b4a\nretries: 3\n"
expect:
  error: DefinitionError
  exit: 2
  match: not a robot definition
