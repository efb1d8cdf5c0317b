description: 12:30:00 as the platform mass (a time, sexagesimal 45000 in YAML 1.1)
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: 12:30:00'
expect:
  error: DefinitionError
  exit: 2
  match: 'platform.mass: the text is not a valid expression: it has the form of a time'
