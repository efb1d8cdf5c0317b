description: ik_seed of 3
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'ik_seed: [2.3, 1.86]'
    - 'ik_seed: [2.3, 1.86, 1]'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: ik_seed
