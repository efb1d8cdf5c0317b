description: a constant named like a keyword
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'rp: 0.15'
    - "rp: 0.15\n  lambda: 1"
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: not a valid constant name
