# Paper Table II row 1: 3 pyramid levels, 3/7,5/2,2; 4/7,5/2,2; 5/7,5/2,2 (coarse to fine).
# The paper gives no widths: 32,128,256 / 32,64,128,256 / 16,32,64,128,256 (the published blocks' widths) reproduce 1.388M.
_target_: posenet_lab.models.PoseNet
_convert_: all
name: table2_row1
image_size: [224, 320]
downsample: bilinear  # or avgpool (the paper's "(p)" versions)
share: none
extractor: null
intrinsics: null
uncertainty: none    # none | gaussian | laplace: a second output sigma (B, 3), posenet_lab.models.uncertainty
blocks:
  - {kind: conv, scale: 4, channels: [32, 128, 256], kernels: [7, 5, 3], strides: [2, 2, 2]}
  - {kind: conv, scale: 2, channels: [32, 64, 128, 256], kernels: [7, 5, 3, 3], strides: [2, 2, 2, 2]}
  - {kind: conv, scale: 1, channels: [16, 32, 64, 128, 256], kernels: [7, 5, 3, 3, 3], strides: [2, 2, 2, 2, 2]}
