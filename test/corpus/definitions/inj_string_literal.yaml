description: 'expression: string literal'
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: "''SECRETtoken_9f8e7d6c5b4a''"'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: literal is not a number
