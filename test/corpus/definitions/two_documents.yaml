description: two YAML documents
kind: definition
input:
  robot: 3RRR
  replace: []
  append: '---

    name: SECRETtoken_9f8e7d6c5b4a

    '
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: not valid YAML
