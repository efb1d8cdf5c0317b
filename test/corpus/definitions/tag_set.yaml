description: '!!set'
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'gravity: [0, 0, -9.81]'
    - 'gravity: !!set {a, b}'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: YAML tag not supported
