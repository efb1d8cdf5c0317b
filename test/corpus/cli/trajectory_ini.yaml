description: trajectory with an INI file
kind: cli
input:
  args:
  - trajectory
  - '{c.ini}'
  files:
    c.ini: '[x]

      key = SECRETtoken_9f8e7d6c5b4a

      '
expect:
  error: DefinitionError
  exit: 2
  match: not valid YAML
