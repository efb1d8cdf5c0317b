description: an unknown robot name
kind: ros_service
input:
  robot: 3RRR
  service: regenerate_model
  request:
    robot: no_such_robot
  params:
    allow_regeneration: true
expect:
  status: REFUSED
