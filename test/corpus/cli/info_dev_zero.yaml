description: info of /dev/zero
kind: cli
input:
  args:
  - info
  - /dev/zero
  files: {}
expect:
  error: DefinitionError
  exit: 2
