description: tab indentation
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  - {type: R, d: l1}'
    - "\t- {type: R, d: l1}"
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: not valid YAML at line
