# The evaluation on the test split. The baselines' parameters are the best, by the mean over the
# 24 validation frames of conf/base's data of the per-frame MSE on the evaluated pixels (the
# quantity IT/OT compares), of the grids in bench/baselines.py (its record in docs/benchmarks.md
# has the search's figures, and the best by median L1 beside them).
evaluate:
  error_maps: 3  # error-map PNGs of the first test frames (sample.png shows the one with most object pixels)
  crop_margin_px: 16  # figures show the objects' bounding box grown by this
  bootstrap:  # 95 % intervals of the median L1 and of IT/OT: frames resampled with replacement
    samples: 2000
    seed: 0
  baselines:
    bilateral:  # cv2.bilateralFilter on float32 depth
      diameter_px: 41  # with sigma_space_px 5 the weights beyond ~15 px are negligible
      sigma_depth_mm: 80.0  # larger than most steps at an object's border: they are smoothed too
      sigma_space_px: 5.0
    realsense:  # librealsense: depth → disparity, spatial, disparity → depth, hole filling
      stereo_baseline_mm: 50.0  # the D435's
      spatial:  # librealsense's option names and ranges
        filter_magnitude: 1
        filter_smooth_alpha: 0.25
        filter_smooth_delta: 50
        holes_fill: 0
      hole_filling: 1  # 0: fill from the left, 1: farthest around, 2: nearest around
    realsense_native:  # the same chain on the D435's own depth frame, then registered to color as
      # rs.align does (Intel's advice); left out, with a warning, where frames carry no native depth
      stereo_baseline_mm: 50.0
      spatial:
        filter_magnitude: 2
        filter_smooth_alpha: 0.25
        filter_smooth_delta: 50
        holes_fill: 0
      hole_filling: 1
