description: duplicate actuator names
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'ik_seed: [2.3, 1.86]'
    - "ik_seed: [2.3, 1.86]\n    actuator_name: leg2_q1"
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: duplicate actuator name
