description: 'expression: open'
kind: definition
input:
  robot: 3RRR
  replace:
  - - '  mass: 2.5'
    - '  mass: "open(''/etc/SECRETtoken_9f8e7d6c5b4a'').read()"'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: not allowed
