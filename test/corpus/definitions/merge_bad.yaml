description: a merge of a list
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - "  <<: [1, 2]\n  mass: 2.5"
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: not valid YAML
