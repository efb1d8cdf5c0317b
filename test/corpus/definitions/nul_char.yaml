description: a NUL character
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'rp: 0.15'
    - "rp: 0.15\0"
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: control or non-printable character
