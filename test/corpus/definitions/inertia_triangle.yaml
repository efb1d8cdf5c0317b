description: inertia violating the triangle inequality
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  inertia: [0.02, 0.02, 0.04, 0, 0, 0]'
    - '  inertia: [0.01, 0.01, 0.05, 0, 0, 0]'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: triangle inequality
