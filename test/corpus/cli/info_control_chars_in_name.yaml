description: a robot argument with control characters
kind: cli
input:
  args:
  - info
  - "no\e[31msuch\arobot"
  files: {}
expect:
  error: DefinitionError
  exit: 2
  match: not a robot name
