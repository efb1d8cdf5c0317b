description: under 1 M characters but over 1 MB of UTF-8
kind: definition
input:
  generate:
    prefix: 'd: '
    repeat: "\xE9\xE9\xE9\xE9"
    times: 130000
expect:
  error: DefinitionError
  exit: 2
  match: too large
