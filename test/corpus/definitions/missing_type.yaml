description: a joint without type
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  - {type: R, d: l1}'
    - '  - {d: l1}'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: 'chain[1].type: missing'
