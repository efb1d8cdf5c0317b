description: 'expression: comprehension'
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: "[x for x in (1, 2)]"'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: comprehension
