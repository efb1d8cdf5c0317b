description: constants is a list
kind: definition
input:
  robot: 3RRR
  replace:
  - - "constants:\n  l1: 0.40\n  l2: 0.35\n  rb: 0.60\n  rp: 0.15\n"
    - 'constants: [SECRETtoken_9f8e7d6c5b4a]

      x: 1

      '
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: 'constants: expected a mapping'
