description: a YAML 1.1 timestamp (quoted) as a link mass
kind: definition
input:
  robot: 3RRR
  replace:
  - - 'mass: 0.9'
    - 'mass: "2001-12-14t21:59:43.10-05:00"'
expect:
  error: DefinitionError
  exit: 2
  match: 'links[1].mass: the text is not a valid expression: it has the form of a date'
