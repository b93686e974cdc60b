description: "Frame relay. Forwards every camera frame unchanged (one copy, the source frame's lineage kept): a compute stage of known cost, to measure and verify a split graph's round trip."
inputs:
  frame: {type: frame, doc: frames to forward}
outputs:
  frame: {type: frame, doc: "the same frames, with this node's own sequence"}
params: {}
