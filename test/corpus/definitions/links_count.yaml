description: one link too many
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  - {mass: 0.9,'
    - "  - {mass: 1.0, com: [0, 0, 0], inertia: [1, 1, 1, 0, 0, 0]}\n  - {mass: 0.9,"
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: 'links: expected coupling_joint-1'
