description: trajectory without points
kind: ros_message
input:
  robot: 3RRR
  messages:
  - topic: platform/trajectory
    message:
      header:
        frame_id: base
      joint_names:
      - platform
      points: []
expect:
  counter: rejected_bad_trajectory
