description: unclosed flow sequence
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'gravity: [0, 0, -9.81]'
    - 'gravity: [0, 0, -9.81, SECRETtoken_9f8e7d6c5b4a'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: not valid YAML
