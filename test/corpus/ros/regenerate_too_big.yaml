description: a definition over 1 MB (the test builds the text from `padding`)
kind: ros_service
input:
  robot: 3RRR
  service: regenerate_model
  request:
    definition_yaml: "name: x\n"
  padding: {field: definition_yaml, char: '#', count: 1048577}
  params:
    allow_regeneration: true
expect:
  status: REFUSED
