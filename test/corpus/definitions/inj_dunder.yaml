description: 'expression: dunder'
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: "().__class__.__bases__[0].__subclasses__()"'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: not allowed
