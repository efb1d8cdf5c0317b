description: replay of an empty file
kind: cli
input:
  args:
  - replay
  - '{e.mcap}'
  files:
    e.mcap: ''
expect:
  error: BagError
  exit: 2
  match: empty file
