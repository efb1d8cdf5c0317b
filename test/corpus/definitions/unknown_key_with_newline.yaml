description: a quoted key with a newline
kind: definition
input:
  robot: 3RRR
  replace: []
  append: '"a\nbSECRETtoken_9f8e7d6c5b4a": 1

    '
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: unknown key
