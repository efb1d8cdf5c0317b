description: a constant named with a long weird name
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'rp: 0.15'
    - "rp: 0.15\n  'SECRETtoken_9f8e7d6c5b4a x': 1"
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: not a valid constant name
