dataset:
  workers: null  # worker processes for per-frame stages; null: every core
  align:
    output: full  # full: the whole LQ image; overlap: cropped to what both cameras see
    overlap_depth_range_m: [0.5, 1.0]  # the overlap crop must be seen by both at these depths
