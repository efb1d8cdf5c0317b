description: an incomplete definition text
kind: ros_service
input:
  robot: 3RRR
  service: regenerate_model
  request:
    definition_yaml: 'name: x

      '
  params:
    allow_regeneration: true
expect:
  status: INVALID_DEFINITION
