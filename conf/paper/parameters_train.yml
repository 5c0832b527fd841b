# The paper's configuration: 32 channels, scale 0.5, L1, ReLU, skip connections, RMSProp.
train:
  max_epochs: 50
  image_scale: 0.5  # the paper's best
  input_mask: hq  # the HQ-derived mask as a 5th channel
  loss_region: paper  # the refined HQ mask
  model:
    channels: 32
    residual: false
    refine_channels: 0  # the network's depth, upsampled: no refinement head
    max_correction_mm: null  # the network gives the depth itself: nothing to bound
    color_jitter: 0.0  # the paper augmented by motions only
    optimizer: rmsprop
    learning_rate: 0.0001
