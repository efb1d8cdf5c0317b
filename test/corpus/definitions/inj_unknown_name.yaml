description: 'expression: unknown name'
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: "SECRETtoken_9f8e7d6c5b4a"'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: unknown name at column 1
