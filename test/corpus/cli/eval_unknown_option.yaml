description: an unknown option
kind: cli
input:
  args:
  - eval
  - 3RRR
  - --frobnicate
  files: {}
expect:
  error: usage
  exit: 2
  match: unrecognized arguments
