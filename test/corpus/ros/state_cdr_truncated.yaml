description: platform/state serialized, cut to 60 of its 180 bytes (inside the pose)
kind: ros_message
input:
  robot: 3RRR
  messages:
  - topic: platform/state
    message:
      header:
        frame_id: base
        stamp:
          sec: 100
      pose:
        position:
          x: 0.01
          y: 0.0
          z: 0.0
        orientation:
          x: 0.0
          y: 0.0
          z: 0.0
          w: 1.0
      twist:
        linear:
          x: 0.1
          y: 0.0
          z: 0.0
        angular:
          x: 0.0
          y: 0.0
          z: 0.0
      accel:
        linear:
          x: 0.0
          y: 0.0
          z: 0.0
        angular:
          x: 0.0
          y: 0.0
          z: 0.5
    truncate_to: 60
expect:
  counter: rejected_invalid_state
