description: a path climbing out of definition_dirs
kind: ros_service
input:
  robot: 3RRR
  service: regenerate_model
  request:
    robot: ../../../../../../etc/hostname
  params:
    allow_regeneration: true
expect:
  status: REFUSED
