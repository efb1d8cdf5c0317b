description: 'expression: eval'
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: "eval(''SECRETtoken_9f8e7d6c5b4a'')"'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: function that is not allowed
