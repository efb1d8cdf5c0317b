description: make-bag with a JSON file
kind: cli
input:
  args:
  - make-bag
  - '{a.json}'
  - --out
  - '{o.mcap}'
  files:
    a.json: '{"k": "SECRETtoken_9f8e7d6c5b4a"}'
expect:
  error: DefinitionError
  exit: 2
  match: not a robot definition
