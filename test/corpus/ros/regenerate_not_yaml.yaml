description: text that is not YAML
kind: ros_service
input:
  robot: 3RRR
  service: regenerate_model
  request:
    definition_yaml: '{{{ not yaml'
  params:
    allow_regeneration: true
expect:
  status: INVALID_DEFINITION
