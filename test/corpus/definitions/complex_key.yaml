description: a complex mapping key
kind: definition
input:
  robot: 3RRR
  replace: []
  append: '? [SECRETtoken_9f8e7d6c5b4a]

    : 1

    '
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: key that is a list or mapping
