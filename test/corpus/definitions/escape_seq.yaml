description: an ANSI escape sequence in a key
kind: definition
input:
  robot: 3RRR
  replace: []
  append: "\e[31mred\e[0m: 1\n"
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: control or non-printable character
