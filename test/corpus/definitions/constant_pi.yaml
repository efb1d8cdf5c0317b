description: a constant named pi
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'rp: 0.15'
    - "rp: 0.15\n  pi: 3"
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: not a valid constant name
