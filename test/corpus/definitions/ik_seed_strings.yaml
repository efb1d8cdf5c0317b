description: ik_seed of strings
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'ik_seed: [2.3, 1.86]'
    - 'ik_seed: [SECRETtoken_9f8e7d6c5b4a, x]'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: 'ik_seed: expected a list of numbers'
