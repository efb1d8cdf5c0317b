description: info of a JSON file
kind: cli
input:
  args:
  - info
  - '{conf.json}'
  files:
    conf.json: '{"password": "SECRETtoken_9f8e7d6c5b4a"}'
expect:
  error: DefinitionError
  exit: 2
  match: not a robot definition
