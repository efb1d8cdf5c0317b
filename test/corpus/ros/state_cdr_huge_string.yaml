description: 'platform/state: frame_id length field 2^32-1 in a 40-byte buffer'
kind: ros_message
input:
  robot: 3RRR
  messages:
  - topic: platform/state
    cdr_hex: 000100006400000000000000ffffffff000000000000000000000000000000000000000000000000
expect:
  counter: rejected_invalid_state
