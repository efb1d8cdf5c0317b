description: Null as gravity component
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'gravity: [0, 0, -9.81]'
    - 'gravity: [0, 0, Null]'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: 'null'
