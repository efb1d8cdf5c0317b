description: 0o17 inside an expression (Python's octal literal, 15)
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: 2 * 0o17'
expect:
  error: DefinitionError
  exit: 2
  match: 'platform.mass: the number at column 5 is not a decimal literal'
