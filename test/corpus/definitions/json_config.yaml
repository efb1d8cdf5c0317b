description: a JSON file with secrets
kind: definition
input: '{"user": "alice", "password": "SECRETtoken_9f8e7d6c5b4a", "token": "SECRETtoken_9f8e7d6c5b4a"}'
expect:
  error: DefinitionError
  exit: 2
  match: not a robot definition
