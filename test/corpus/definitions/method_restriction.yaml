description: a 3T0R robot with a 2-joint leg
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'platform_dof: [x, y, rz]'
    - 'platform_dof: [x, y, z]'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: method restriction
