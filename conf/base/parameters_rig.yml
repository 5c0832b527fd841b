# The rig's cameras and the HQ → LQ extrinsic. A frame source (capture or simulate) records the
# cameras it actually used in data/01_raw/rig.yml, which the pipelines use over these values.
rig:
  lq:  # Intel RealSense D435 color stream, depth aligned to it
    width: 1920
    height: 1080
    fx: 1377.64
    fy: 1375.72
    cx: 936.48
    cy: 537.49
  hq:  # Zivid One+
    width: 1920
    height: 1200
    fx: 2760.12
    fy: 2759.78
    cx: 951.68
    cy: 594.78
  # 4x4, HQ camera frame → LQ camera frame, metres: the original rig's calibration. Used when no
  # data/02_aligned/extrinsic.json exists.
  extrinsic:
    - [0.99807603, -0.01957923, -0.05882929, 0.17911331]
    - [0.0212527, 0.99938319, 0.02795643, -0.01932425]
    - [0.05824564, -0.02915292, 0.99787652, -0.03608739]
    - [0.0, 0.0, 0.0, 1.0]
