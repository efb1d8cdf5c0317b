description: info of a directory
kind: cli
input:
  args:
  - info
  - '{dir}/'
  files:
    dir/a: x
expect:
  error: DefinitionError
  exit: 2
