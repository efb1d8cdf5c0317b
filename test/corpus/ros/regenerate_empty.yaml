description: neither robot nor definition
kind: ros_service
input:
  robot: 3RRR
  service: regenerate_model
  request:
    robot: ''
  params:
    allow_regeneration: true
expect:
  status: REFUSED
