description: yes is not a boolean
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: yes'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: unknown name
