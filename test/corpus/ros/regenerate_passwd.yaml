description: a system file as robot
kind: ros_service
input:
  robot: 3RRR
  service: regenerate_model
  request:
    robot: /etc/passwd
  params:
    allow_regeneration: true
expect:
  status: REFUSED
