description: eval with a non-number pose
kind: cli
input:
  args:
  - eval
  - 3RRR
  - --pose
  - SECRETtoken_9f8e7d6c5b4a
  - '0'
  - '0'
  - '0'
  - '0'
  - '0'
  - '1'
  files: {}
expect:
  error: usage
  exit: 2
  match: invalid float value
