description: an unknown top key
kind: definition
input:
  robot: 3RRR
  replace: []
  append: 'colour: SECRETtoken_9f8e7d6c5b4a

    '
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: 'colour: unknown key'
