# Datasets of the pipelines, named as in DESIGN.md; layers show in kedro-viz.

raw_frames:
  type: depth_denoise.datasets.RawFramesDataset
  path: data/01_raw/frames
  metadata:
    kedro-viz:
      layer: raw

recorded_rig:  # the cameras a frame source recorded; absent until one ran
  type: depth_denoise.datasets.OptionalDataset
  dataset:
    type: yaml.YAMLDataset
    filepath: data/01_raw/rig.yml
  metadata:
    kedro-viz:
      layer: raw

extrinsic:  # the calibration result; the align stage falls back to rig.extrinsic while it is absent
  type: depth_denoise.datasets.OptionalDataset
  dataset:
    type: json.JSONDataset
    filepath: data/02_aligned/extrinsic.json
  metadata:
    kedro-viz:
      layer: intermediate

calibration_residuals_plot:
  type: matplotlib.MatplotlibDataset
  filepath: data/08_reporting/calibration_residuals.png
  metadata:
    kedro-viz:
      layer: reporting

aligned_frames:
  type: depth_denoise.datasets.FrameStoreDataset
  filepath: data/02_aligned/frames.zarr
  metadata:
    kedro-viz:
      layer: intermediate

calibration_frames:
  type: depth_denoise.datasets.RawFramesDataset
  path: data/01_raw/calibration
  metadata:
    kedro-viz:
      layer: raw

ground_truth:  # simulated rig only; no stage reads it but the evaluation
  type: depth_denoise.datasets.NpzFolderDataset
  path: data/01_raw/ground_truth
  metadata:
    kedro-viz:
      layer: raw

true_extrinsic:  # saved after ground_truth, into its folder
  type: json.JSONDataset
  filepath: data/01_raw/ground_truth/extrinsic.json
  metadata:
    kedro-viz:
      layer: raw

masked_frames:
  type: depth_denoise.datasets.FrameStoreDataset
  filepath: data/03_masked/frames.zarr
  metadata:
    kedro-viz:
      layer: primary

mask_overlays:  # PNGs of the first few masked frames
  type: partitions.PartitionedDataset
  path: data/08_reporting/masks
  dataset: matplotlib.MatplotlibDataset
  filename_suffix: .png
  metadata:
    kedro-viz:
      layer: reporting

split:  # train / val / test source frame ids
  type: json.JSONDataset
  filepath: data/05_model_input/split.json
  metadata:
    kedro-viz:
      layer: model_input

augmented_frames:  # training pairs and their augmentations
  type: depth_denoise.datasets.FrameStoreDataset
  filepath: data/04_augmented/frames.zarr
  metadata:
    kedro-viz:
      layer: feature

augmentation_figures:
  type: partitions.PartitionedDataset
  path: data/08_reporting/augmentation
  dataset: matplotlib.MatplotlibDataset
  filename_suffix: .png
  metadata:
    kedro-viz:
      layer: reporting

models_dir:  # Lightning writes checkpoints (best one as best.ckpt) and CSV logs here
  type: depth_denoise.datasets.FolderDataset
  path: data/06_models
  metadata:
    kedro-viz:
      layer: models

model:  # a summary of the training run: best checkpoint, losses, throughput, hyperparameters
  type: json.JSONDataset
  filepath: data/06_models/model.json
  metadata:
    kedro-viz:
      layer: models

training_loss_plot:
  type: matplotlib.MatplotlibDataset
  filepath: data/08_reporting/loss_curve.png
  metadata:
    kedro-viz:
      layer: reporting

best_params:  # the best trial's train overrides
  type: yaml.YAMLDataset
  filepath: data/06_models/best_params.yml
  metadata:
    kedro-viz:
      layer: models

predictions:  # per test frame: the model's depth and each baseline's (mm)
  type: depth_denoise.datasets.NpzFolderDataset
  path: data/07_model_output/predictions
  metadata:
    kedro-viz:
      layer: model_output

frame_metrics:  # one row per test frame, reference and method
  type: pandas.CSVDataset
  filepath: data/08_reporting/frame_metrics.csv
  load_args:
    dtype: {frame_id: str}  # ids like 00001 stay strings
  save_args:
    index: false
  metadata:
    kedro-viz:
      layer: reporting

metrics:
  type: json.JSONDataset
  filepath: data/08_reporting/metrics.json
  metadata:
    kedro-viz:
      layer: reporting

box_plots:  # target.png (against the HQ depth), ground_truth.png (simulated data)
  type: partitions.PartitionedDataset
  path: data/08_reporting/box_plots
  dataset: matplotlib.MatplotlibDataset
  filename_suffix: .png
  metadata:
    kedro-viz:
      layer: reporting

sample_figure:  # like the paper's Fig. 1
  type: matplotlib.MatplotlibDataset
  filepath: data/08_reporting/sample.png
  metadata:
    kedro-viz:
      layer: reporting

error_maps:
  type: partitions.PartitionedDataset
  path: data/08_reporting/error_maps
  dataset: matplotlib.MatplotlibDataset
  filename_suffix: .png
  metadata:
    kedro-viz:
      layer: reporting

lq_frames:  # frames of a D435 alone (no HQ camera): <id>.npz or <id>_color.png + <id>_depth.png
  type: depth_denoise.datasets.LqFramesDataset
  path: data/01_raw/lq_frames
  metadata:
    kedro-viz:
      layer: raw

denoised_frames:  # kedro run --pipeline=predict: <id>.npz (depth mm, mask) and <id>.png (16-bit mm)
  type: depth_denoise.datasets.DenoisedFramesDataset
  path: data/07_model_output/denoised
  metadata:
    kedro-viz:
      layer: model_output

predict_previews:  # LQ RGB and mask, LQ depth, denoised depth and the change, of the first frames
  type: partitions.PartitionedDataset
  path: data/08_reporting/predict
  dataset: matplotlib.MatplotlibDataset
  filename_suffix: .png
  metadata:
    kedro-viz:
      layer: reporting
