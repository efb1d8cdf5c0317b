description: 'expression: lambda'
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: "(lambda: 0.6)()"'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: not allowed
