description: 0b11 as a link mass (Python's binary literal, 3)
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'mass: 1.2'
    - 'mass: 0b11'
expect:
  error: DefinitionError
  exit: 2
  match: 'links[0].mass: the number at column 1 is not a decimal literal (hexadecimal, binary and octal'
