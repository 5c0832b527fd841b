# The evaluation on the test split. The baselines' parameters are the best of a grid searched on
# the 56 frames of conf/base's data that the evaluation does not report on (bench/baselines.py):
# median L1 3.52 mm (bilateral) and 3.63 mm (realsense) against the input's 4.07 mm.
evaluate:
  error_maps: 3  # error-map PNGs of the first test frames (sample.png shows the one with most object pixels)
  crop_margin_px: 16  # figures show the objects' bounding box grown by this
  bootstrap:  # 95 % intervals of the median L1 and of IT/OT: frames resampled with replacement
    samples: 2000
    seed: 0
  baselines:
    bilateral:  # cv2.bilateralFilter on float32 depth
      diameter_px: 9
      sigma_depth_mm: 10.0  # smaller than a depth step between surfaces, which stays sharp
      sigma_space_px: 20.0
    realsense:  # librealsense: depth → disparity, spatial, disparity → depth, hole filling
      stereo_baseline_mm: 50.0  # the D435's
      spatial:  # librealsense's option names and ranges
        filter_magnitude: 3
        filter_smooth_alpha: 0.75
        filter_smooth_delta: 20
        holes_fill: 0
      hole_filling: 1  # 0: fill from the left, 1: farthest around, 2: nearest around
    realsense_native:  # the same chain on the D435's own depth frame, then registered to color as
      # rs.align does (Intel's advice); left out, with a warning, where frames carry no native depth
      stereo_baseline_mm: 50.0
      spatial:
        filter_magnitude: 3
        filter_smooth_alpha: 0.75
        filter_smooth_delta: 20
        holes_fill: 0
      hole_filling: 1
