description: 'expression: walrus'
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: "(l1 := 2)"'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: assignment
