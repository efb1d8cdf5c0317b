description: 1e3_0 as the platform mass (an underscore in the exponent, 1e30)
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: 1e3_0'
expect:
  error: DefinitionError
  exit: 2
  match: 'digit-group underscores are not allowed'
