# The evaluation on the test split; the baselines' parameters were tuned on the validation split
# (bench/baselines.py prints the search).
evaluate:
  error_maps: 3  # error-map PNGs of the first test frames (the first is also sample.png)
  crop_margin_px: 16  # figures show the objects' bounding box grown by this
  baselines:
    bilateral:  # cv2.bilateralFilter on float32 depth
      diameter_px: 9
      sigma_depth_mm: 20.0
      sigma_space_px: 5.0
    realsense:  # librealsense: depth → disparity, spatial, disparity → depth, hole filling
      stereo_baseline_mm: 50.0  # the D435's
      spatial:  # librealsense's option names and ranges
        filter_magnitude: 2
        filter_smooth_alpha: 0.5
        filter_smooth_delta: 20
        holes_fill: 0
      hole_filling: 1  # 0: fill from the left, 1: farthest around, 2: nearest around
