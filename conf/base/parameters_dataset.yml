dataset:
  workers: null  # worker processes for per-frame stages; null: every core
  calibration:
    method: board_pose  # board_pose (2D corners + board geometry) or depth_points (the paper's)
    min_corners: 6  # a capture with fewer corners seen by both cameras is skipped
    depth_window_px: 5  # depth_points: every depth in this window around a corner must be valid ...
    max_depth_step_mm: 20.0  # ... and span less than this (no depth edge)
    inlier_threshold_mm: 10.0  # depth_points: RANSAC inlier distance; also the RMSE's inliers
    ransac_iterations: 500
    seed: 0
    icp:  # optional refinement, kept only when it lowers the corner correspondences' RMSE
      enabled: false  # the paper found ICP made the alignment worse
      voxel_m: 0.005
      max_distance_m: 0.02
      max_depth_m: 1.2  # only the board: points farther away (the room) stay out
    board:  # the ChArUco board of the calibration captures (OpenCV's cv2.aruco.CharucoBoard)
      squares_x: 7
      squares_y: 5
      square_m: 0.04
      marker_m: 0.03
      dictionary: DICT_4X4_50
  align:
    output: full  # full: the whole LQ image; overlap: cropped to what both cameras see
    overlap_depth_range_m: [0.5, 1.0]  # the overlap crop must be seen by both at these depths
