# Paper Table II row 5: feature pyramid extractor 3/7,5/2,2 shared by both images + blocks of 2; 3; 4 conv.
# Widths as the published Table II row 6 network; they reproduce 1.455M. Blocks run coarse (level 3) to fine (level 1).
_target_: posenet_lab.models.PoseNet
_convert_: all
name: table2_row5
image_size: [224, 320]
downsample: bilinear  # unused: the feature pyramid downsamples by its strided convolutions
share: none
intrinsics: null
uncertainty: none    # none | gaussian | laplace: a second output sigma (B, 3), posenet_lab.models.uncertainty
extractor: {channels: [16, 32, 64], kernels: [7, 5, 3], strides: [2, 2, 2]}
blocks:
  - {kind: conv, level: 3, channels: [128, 256], kernels: [3, 3], strides: [2, 2]}
  - {kind: conv, level: 2, channels: [64, 128, 256], kernels: [3, 3, 3], strides: [2, 2, 2]}
  - {kind: conv, level: 1, channels: [32, 64, 128, 256], kernels: [5, 3, 3, 3], strides: [2, 2, 2, 2]}
