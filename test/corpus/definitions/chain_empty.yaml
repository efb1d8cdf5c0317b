description: an empty chain
kind: definition
input:
  robot: 3RRR
  replace:
  - - "chain:\n  - {type: R}                 # q1, active\n  - {type: R, d: l1}          # q2\n  - {type: R, d:\
      \ l2}          # q3: coupling joint\n"
    - 'chain: []

      '
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: 'chain: expected a non-empty list'
