# The paper's scale: 1024 full-size frame pairs.
simulate:
  num_frames: 1024
  num_calibration_frames: 10
  resolution_scale: 1.0
