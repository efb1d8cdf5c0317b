description: Latin-1 text (not UTF-8)
kind: definition
input:
  hex: 6e616d653a20e9e9e90a
expect:
  error: DefinitionError
  exit: 2
  match: not UTF-8
