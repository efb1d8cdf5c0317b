description: a BEL control character
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'name: 3RRR'
    - "name: 3RRR\a"
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: control or non-printable character
