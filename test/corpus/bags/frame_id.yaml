description: inputs in another frame
kind: bag
input:
  recipe:
    from: 3RRR
    info:
      base_frame: elsewhere
  options: {}
expect:
  error: BagError
  match: frame_id
  exit: 2
