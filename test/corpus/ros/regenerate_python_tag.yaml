description: a YAML python object tag
kind: ros_service
input:
  robot: 3RRR
  service: regenerate_model
  request:
    definition_yaml: 'name: !!python/object/apply:os.system [''true'']

      '
  params:
    allow_regeneration: true
expect:
  status: INVALID_DEFINITION
