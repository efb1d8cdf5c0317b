description: active joint 0
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'active_joint: 1'
    - 'active_joint: 0'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: active_joint
