description: inconsistent indentation
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  l2: 0.35'
    - '    l2: 0.35'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: not valid YAML
