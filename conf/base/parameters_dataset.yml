dataset:
  workers: null  # worker processes for per-frame stages; null: every core
  cluster: null  # null: those processes; local: a Dask LocalCluster of them; tcp://host:8786: the Dask
                 # scheduler there (align, mask, augment: each task writes its own frame into the store,
                 # which must then be on a filesystem every worker reaches; pip install -e '.[cluster]')
  calibration:
    method: board_pose  # board_pose (2D corners + board geometry) or depth_points (the paper's)
    max_rmse_mm: 20.0  # align refuses an extrinsic whose corner RMSE is above this (a wrong intrinsic
                       # or board); the corners' LQ depth enters it, so a D435 within its 2 % Z-accuracy
                       # adds up to 17 mm at 0.85 m (the default data gives about 7 mm, its unit 1.5 % off)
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
    depth_range_m: [0.1, 10.0]  # a raw frame whose median depth (read as mm) lies outside is refused:
                                # depth in metres or micrometres
  mask_overlays: 4  # PNGs of the first frames' masks in data/08_reporting/masks
  mask:  # object masks in point-cloud space; counts are voxels of voxel_m (resolution-independent)
    voxel_m: 0.003  # clustering grid; labels go back to every point
    plane_distance_m: 0.005  # RANSAC inlier distance of the support plane
    plane_iterations: 500
    min_height_m: 0.003  # the objects: points this far above the plane ...
    max_height_m: 0.4  # ... up to this height
    box_min_m: null  # optional crop box in the LQ camera frame, [x, y, z] metres
    box_max_m: null
    background_points_m: []  # optional hand-picked background points, as in the paper
    background_distance_m: 0.02  # surfaces this close to one of them are background
    normal_neighbours: 20
    region_neighbours: 20  # region growing (the paper: 20 neighbours, 7.5 degrees)
    region_angle_deg: 7.5
    region_min_points: 20
    support_distance_m: 0.004  # a surface whose median height is below this is the support
    dbscan_eps_m: 0.01  # DBSCAN (the paper: eps 1 cm)
    dbscan_min_points: 10
    keep_within_m: 0.3  # clusters this close to a kept one are kept too (the paper: 0.15 m, for
                        # compositions tighter than the simulated ones)
    min_cluster_points: 100  # smaller clusters are outliers
    lq_dbscan_eps_m: 0.01  # DBSCAN of the LQ cloud inside the HQ mask
    lq_dbscan_min_points: 10
    seed: 0
  lq_mask:  # the mask from the LQ frame alone (masking/lq_mask.py): what a robot with only a D435 computes
    width_px: 480  # a wider frame is area-downscaled to this width first (the values below are tuned at
                   # 480x270; on 8 full-size 1920x1080 frames: IoU 0.92 vs the true mask, 0.73 at full size)
    voxel_m: 0.003  # clustering grid, as for the HQ mask
    plane_distance_m: 0.006  # RANSAC inlier distance of the support plane
    plane_iterations: 500
    plane_stride: 4  # every 4th LQ point enters the plane's RANSAC (speed: a full-size frame has 2 M)
    min_height_m: 0.005  # the objects: points this far above the plane ...
    max_height_m: 0.4  # ... up to this height
    dbscan_eps_m: 0.01
    dbscan_min_points: 10
    keep_within_m: 0.3  # clusters this close to a kept one are kept too
    min_cluster_points: 100  # smaller clusters are outliers (flying pixels, stray depth)
    closing_px: 3  # a closing of this radius joins what the LQ depth left apart
    border_px: 3  # a band this wide around the mask is decided by color ...
    color_margin: 200.0  # ... where one of the two mean squared color distances is this much nearer
    seed: 0
  split:  # by source frame, before augmenting: no augmentation of a val or test frame trains
    fractions: [0.4, 0.3, 0.3]  # train, val, test (the paper: 0.9, 0.05, 0.05); frames unseen_<n>
                                  # all go to a fourth list, test_unseen
    seed: 0
    train_frames: null  # at most this many of the training frames (the first of the seeded order: a
                        # smaller count's are among a larger one's; val and test unchanged): bench/scaling.py
  augment:  # random rigid motions in 3D of each training pair (the paper: K = 50, 5 deg, 10 cm)
    num_augmentations: 4  # K: each training pair gives K + 1 pairs
    max_rotation_deg: 5.0  # about each axis, through the objects' centroid
    max_translation_m: 0.1  # along each axis
    min_visible_fraction: 0.5  # of the source's object pixels; else the motion is drawn again ...
    max_tries: 10  # ... up to this many times
    context_px: 32  # pixels around the objects that move with them (the network blanks the rest);
                    # null moves the whole frame, as the paper did
    lq_depth_step_mm: 0.25  # stored depth rounded to this (null: as computed): the D435 measures whole
                            # millimetres, the HQ camera about 0.2 mm; rounded, a store compresses to
    hq_depth_step_mm: 0.0625  # about half (powers of two: exact in float32)
    seed: 0
  augmentation_figures: 3  # PNGs of sources beside an augmentation in data/08_reporting/augmentation
