description: 'platform/state: only the 4-byte CDR encapsulation header'
kind: ros_message
input:
  robot: 3RRR
  messages:
  - topic: platform/state
    cdr_hex: '00010000'
expect:
  counter: rejected_invalid_state
