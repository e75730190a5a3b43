# Paper Table II row 4: 4 pyramid levels, 2/7,5/2,2; 2/7,5/4,2; 3/7,5/4,2; 3/7,5/4,4.
# Widths 64, 128 and 32, 128, 256 as the published code.
_target_: posenet_lab.models.PoseNet
_convert_: all
name: table2_row4
image_size: [224, 320]
downsample: bilinear  # or avgpool (the paper's "(p)" versions)
share: none
extractor: null
intrinsics: null
uncertainty: none    # none | gaussian | laplace: a second output sigma (B, 3), posenet_lab.models.uncertainty
blocks:
  - {kind: conv, scale: 8, channels: [64, 128], kernels: [7, 5], strides: [2, 2]}
  - {kind: conv, scale: 4, channels: [64, 128], kernels: [7, 5], strides: [4, 2]}
  - {kind: conv, scale: 2, channels: [32, 128, 256], kernels: [7, 5, 3], strides: [4, 2, 2]}
  - {kind: conv, scale: 1, channels: [32, 128, 256], kernels: [7, 5, 3], strides: [4, 4, 2]}
