description: trajectory with two joints
kind: ros_message
input:
  robot: 3RRR
  messages:
  - topic: platform/trajectory
    message:
      header:
        frame_id: base
      joint_names:
      - a
      - b
      points:
      - transforms:
        - translation:
            x: 0.01
          rotation:
            w: 1.0
expect:
  counter: rejected_bad_trajectory
