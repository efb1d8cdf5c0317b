description: a JSON list
kind: definition
input: '["SECRETtoken_9f8e7d6c5b4a", "SECRETtoken_9f8e7d6c5b4a", 1, 2]'
expect:
  error: DefinitionError
  exit: 2
  match: expected a mapping
