description: 6UPS sample in the frame odom
kind: ros_message
input:
  robot: 6UPS
  messages:
  - topic: platform/state
    message:
      header:
        frame_id: odom
        stamp:
          sec: 100
      pose:
        position:
          x: 0.0
          y: 0.0
          z: 5.0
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
expect:
  counter: rejected_frame_id
