description: info with YAML 1.1 values
kind: cli
input:
  args:
  - info
  - '{y.yaml}'
  files:
    y.yaml:
      robot: 3RRR
      replace:
      - - 'coupling_joint: 3'
        - 'coupling_joint: 03'
      append: ''
      prepend: ''
expect:
  error: DefinitionError
  exit: 2
  match: expected an integer
smoke: true
