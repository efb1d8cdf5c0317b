description: a leading-zero number where an expression goes
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'rp: 0.15'
    - 'rp: 017'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: constants are named numbers
