description: regeneration without allow_regeneration
kind: ros_service
input:
  robot: 3RRR
  service: regenerate_model
  request:
    robot: 3RPR
expect:
  status: DISABLED
