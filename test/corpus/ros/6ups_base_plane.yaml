description: '6UPS platform in the base plane: parallel singularity'
kind: ros_message
input:
  robot: 6UPS
  messages:
  - topic: platform/state
    message:
      header:
        frame_id: base
        stamp:
          sec: 100
      pose:
        position:
          x: 0.0
          y: 0.0
          z: 0.0
        orientation:
          x: 0.0
          y: 0.0
          z: 0.0
          w: 1.0
      twist:
        linear:
          x: 0.0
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
          z: 0.0
expect:
  counter: rejected_singular
