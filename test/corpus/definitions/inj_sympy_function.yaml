description: 'expression: sympy function'
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: "exp(1)"'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: function that is not allowed
