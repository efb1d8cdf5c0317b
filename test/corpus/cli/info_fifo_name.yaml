description: a robot name that is a path to nowhere
kind: cli
input:
  args:
  - info
  - /nonexistent/SECRETtoken_9f8e7d6c5b4a.yaml
  files: {}
expect:
  error: DefinitionError
  exit: 2
  match: file not found
