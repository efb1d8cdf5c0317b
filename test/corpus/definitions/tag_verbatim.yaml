description: a verbatim tag
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'l1: 0.40'
    - 'l1: !<tag:example.org,2000:x> 1'
  append: ''
  prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: YAML tag not supported
