description: trajectory point with NaN translation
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
        - translation:
            x: .nan
          rotation:
            w: 1.0
expect:
  counter: rejected_non_finite
