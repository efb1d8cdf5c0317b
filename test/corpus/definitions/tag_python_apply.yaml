description: python/object/apply
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'l1: 0.40'
    - 'l1: !!python/object/apply:os.system [''echo SECRETtoken_9f8e7d6c5b4a'']'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: YAML tag not supported
