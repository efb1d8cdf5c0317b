description: a point with two transforms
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
      points:
      - transforms:
        - &id001
          translation:
            x: 0.01
          rotation:
            w: 1.0
        - *id001
expect:
  counter: rejected_bad_trajectory
