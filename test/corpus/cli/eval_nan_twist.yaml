description: eval with a NaN twist
kind: cli
input:
  args:
  - eval
  - 3RRR
  - --twist
  - nan
  - '0'
  - '0'
  - '0'
  - '0'
  - '0'
  files: {}
expect:
  error: StateError
  exit: 2
