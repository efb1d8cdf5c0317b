description: '!!omap'
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'gravity: [0, 0, -9.81]'
    - 'gravity: !!omap [a: 1]'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: YAML tag not supported
