# Paper Table II row 2: 3 pyramid levels, 3/7,5/4,2; 4/7,5/4,2; 5/7,5/4,2.
# The paper gives no widths: those of row 1 reproduce 1.272M.
_target_: posenet_lab.models.PoseNet
_convert_: all
name: table2_row2
image_size: [224, 320]
downsample: bilinear  # or avgpool (the paper's "(p)" versions)
share: none
extractor: null
intrinsics: null
uncertainty: none    # none | gaussian | laplace: a second output sigma (B, 3), posenet_lab.models.uncertainty
blocks:
  - {kind: conv, scale: 4, channels: [32, 128, 256], kernels: [7, 5, 3], strides: [4, 2, 2]}
  - {kind: conv, scale: 2, channels: [32, 64, 128, 256], kernels: [7, 5, 3, 3], strides: [4, 2, 2, 2]}
  - {kind: conv, scale: 1, channels: [16, 32, 64, 128, 256], kernels: [7, 5, 3, 3, 3], strides: [4, 2, 2, 2, 2]}
