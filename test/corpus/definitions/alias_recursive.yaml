description: a recursive alias
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'gravity: [0, 0, -9.81]'
    - 'gravity: &g [0, 0, *g]'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: 'gravity[2]: expected a number'
