description: gravity with 2 items
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'gravity: [0, 0, -9.81]'
    - 'gravity: [0, -9.81]'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: gravity
