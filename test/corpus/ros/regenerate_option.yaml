description: an option as robot
kind: ros_service
input:
  robot: 3RRR
  service: regenerate_model
  request:
    robot: --help
  params:
    allow_regeneration: true
expect:
  status: REFUSED
