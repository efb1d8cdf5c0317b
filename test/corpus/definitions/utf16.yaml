description: UTF-16 text with BOM
kind: definition
input:
  hex: fffe6e0061006d0065003a00200078000a00
expect:
  error: DefinitionError
  exit: 2
  match: not UTF-8
