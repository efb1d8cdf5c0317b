description: inertia not positive definite
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  inertia: [0.02, 0.02, 0.04, 0, 0, 0]'
    - '  inertia: [0.02, -0.02, 0.04, 0, 0, 0]'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: not positive definite
