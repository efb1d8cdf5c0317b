description: 0x1F as the platform mass (Python's hexadecimal literal, 31)
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: 0x1F'
expect:
  error: DefinitionError
  exit: 2
  match: 'platform.mass: the number at column 1 is not a decimal literal (hexadecimal'
