description: no platform mass
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5

      '
    - ''
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: 'platform.mass: missing required key'
