description: no home
kind: definition
input:
  robot: 3RRR
  replace:
  - - "home:\n  position: [0, 0, 0]\n  euler: [0, 0, 0]\n"
    - ''
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: 'home: missing required key'
