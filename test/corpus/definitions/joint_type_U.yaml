description: joint type U
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  - {type: R, d: l1}'
    - '  - {type: U, d: l1}'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: expected 'R' or 'P'
