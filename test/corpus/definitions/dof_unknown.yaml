description: an unknown DOF set
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'platform_dof: [x, y, rz]'
    - 'platform_dof: [x, y, q]'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: platform_dof
