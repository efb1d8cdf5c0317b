description: trajectory in frame odom
kind: ros_message
input:
  robot: 3RRR
  messages:
  - topic: platform/trajectory
    message:
      header:
        frame_id: odom
      joint_names:
      - platform
      points:
      - transforms:
        - translation:
            x: 0.01
          rotation:
            w: 1.0
expect:
  counter: rejected_frame_id
