description: 2001-12-14 as the platform mass (arithmetic would give 1975)
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: 2001-12-14'
expect:
  error: DefinitionError
  exit: 2
  match: 'platform.mass: the text is not a valid expression: it has the form of a date'
