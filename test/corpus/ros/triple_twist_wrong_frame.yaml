description: pose/twist/accel with the twist in another frame
kind: ros_message
input:
  robot: 3RRR
  messages:
  - topic: platform/pose
    message:
      header:
        frame_id: base
        stamp: &id001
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
  - topic: platform/twist
    message:
      header:
        frame_id: map
        stamp: *id001
      twist:
        linear:
          x: 0.1
          y: 0.0
          z: 0.0
        angular:
          x: 0.0
          y: 0.0
          z: 0.0
  - topic: platform/accel
    message:
      header:
        frame_id: base
        stamp: *id001
      accel:
        linear:
          x: 0.0
          y: 0.0
          z: 0.0
        angular:
          x: 0.0
          y: 0.0
          z: 0.5
expect:
  counter: rejected_frame_id
