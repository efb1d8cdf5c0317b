description: 'expression: arity'
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: "atan2(1)"'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: takes 2 argument
