description: ~/evaluate with a zero quaternion
kind: ros_service
input:
  robot: 3RRR
  service: evaluate
  request:
    state:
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
          w: 0.0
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
  status: BAD_QUATERNION
