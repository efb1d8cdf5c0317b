description: 'platform/state: big-endian encapsulation with garbage (rclpy.serialization
  path)'
kind: ros_message
input:
  robot: 3RRR
  messages:
  - topic: platform/state
    cdr_hex: 00000000deadbeefdeadbeefdeadbeefdeadbeefdeadbeefdeadbeef
expect:
  counter: rejected_invalid_state
