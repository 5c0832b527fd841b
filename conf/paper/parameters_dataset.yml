# The paper's split and augmentation: 1024 captures → about 51,000 training pairs.
dataset:
  split:
    fractions: [0.9, 0.05, 0.05]
  augment:
    num_augmentations: 50
