description: 1_000 as the platform mass (digit-group underscores, 1000)
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: 1_000'
expect:
  error: DefinitionError
  exit: 2
  match: 'platform.mass: the number at column 1 is not a decimal literal (digit-group underscores'
