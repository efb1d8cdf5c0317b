description: --parameters 7
kind: cli
input:
  args:
  - info
  - 3RRR
  - --parameters
  - '7'
  files: {}
expect:
  error: usage
  exit: 2
  match: invalid choice
