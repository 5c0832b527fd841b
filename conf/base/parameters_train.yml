# A small model that trains in a few minutes on 2 CPU cores; --env paper is the paper's.
train:
  seed: 0
  max_epochs: 20  # the checkpoint kept is the one of the lowest validation loss
  batch_size: 4
  loader_workers: 2  # worker processes reading the zarr stores
  image_scale: 0.25  # images are scaled by this before the network (the paper's best: 0.5; here 0.25
                     # deployed better on the validation split and runs 4x faster); the augment stage
                     # writes its frames at this scale
  online_augmentation: false  # true: the augment stage stores no frames (only its parameters) and the
                              # training's loader workers draw the K motions of each pair as it reads them
  detail_threshold_mm: 6.0  # a residual model's output keeps the LQ depth's fine band (below the network's
                           # scale) shrunk by this soft threshold: smaller detail is noise, larger an edge
                           # (0 keeps it all); bench/baselines.py searches it on the validation split
  input_mask: none  # the mask channel: none (4 input channels: the network denoises the whole frame and
                    # a D435 alone needs no mask), hq (the paper's: the HQ-derived mask; deployed, the
                    # LQ-only mask stands in for it) or lq (the LQ-only mask); the loss region is
                    # train.loss_region's in every case
  loss_region: trusted  # paper: the HQ-derived mask after its LQ refinement (the paper's); trusted: that mask
                        # before the refinement, edges included, less the pixels where the aligned HQ depth
                        # cannot be trusted (a 3x3 neighbour more than 10 mm off: two surfaces compete there)
  devices: 1  # training processes per node: GPUs, or CPU processes where there is none
  num_nodes: 1
  strategy: auto  # ddp for more than one process (devices × num_nodes)
  precision: "32"  # 32, bf16-mixed or 16-mixed (the paper: mixed precision on its GPUs)
  launcher: torchrun  # several processes on this node (torchrun) or across nodes of a SLURM job (srun)
  model:
    channels: 8  # feature maps at the first level (the paper's best: 32)
    bilinear: true  # upsampling by interpolation (else transposed convolutions)
    input_skips: true  # the paper's extra skip connections: the pooled input at every level
    relu_output: true
    valid_channel: false  # a 6th input channel: where the LQ depth is valid
    residual: true  # predict a correction added to the LQ depth (beyond the paper)
    color_jitter: 0.5  # training: each sample's RGB channels permuted and scaled by gains in 1 ± this, so a
                       # label's colours do not name the object (and its material bias) to the network; 0: off
    max_correction_mm: 30.0  # the correction saturates (tanh) at this: enough for a unit's bias (1.5 % of 0.6 m:
                             # 9 mm) and a material's (up to 12 mm), not to invent a surface; null: unbounded.
                             # Searched on the validation split (bench/scaling.py's data, 96 frames): 15, 30, 60
    loss: l1  # l1 (the paper's eq. 4), l2 or huber
    optimizer: adam  # adam or rmsprop (momentum 0.9, weight decay 1e-8)
    learning_rate: 0.001
    lr_patience: 3  # ReduceLROnPlateau on the validation loss
    depth_scale_mm: 1000.0  # depth enters the network in metres
    refine_channels: 16  # > 0: a refinement head of this width at the camera's resolution learns the fine
                         # band (train.detail_threshold_mm's band is where it starts); the augment stage
                         # then writes full-size frames; 0: the fixed band alone (8: the unseen objects'
                         # IT/OT 54 % instead of 49; 0 with loss_region paper: 79 %, but 5x faster deployed)
    refine_loss: l2  # the head's loss (the coarse chain keeps `loss`): l2 weighs the large errors at
                     # edges as IT/OT does
