description: actuator name with spaces
kind: definition
input:
  robot: 3RRR
  replace:
  - - "    active_joint: 1\n    ik_seed: [2.3, 1.86]\n  - base: {position: [\"rb*cos(2"
    - "    active_joint: 1\n    actuator_name: 'a SECRETtoken_9f8e7d6c5b4a'\n    ik_seed: [2.3, 1.86]\n  - base:\
      \ {position: [\"rb*cos(2"
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: 'actuator_name: expected a name'
