dataset:
  workers: null  # worker processes for per-frame stages; null: every core
  calibration:
    board:  # the ChArUco board of the calibration captures (OpenCV's cv2.aruco.CharucoBoard)
      squares_x: 7
      squares_y: 5
      square_m: 0.04
      marker_m: 0.03
      dictionary: DICT_4X4_50
  align:
    output: full  # full: the whole LQ image; overlap: cropped to what both cameras see
    overlap_depth_range_m: [0.5, 1.0]  # the overlap crop must be seen by both at these depths
