# Paper Table I row 8: 4 blocks, 3 conv / 9,5 / 8,4.
# The paper gives no widths: 32, 96, 256 (as row 7) reproduce 1.276M.
_target_: posenet_lab.models.PoseNet
_convert_: all
name: table1_row8
image_size: [224, 320]
downsample: bilinear
share: none
extractor: null
intrinsics: null
uncertainty: none    # none | gaussian | laplace: a second output sigma (B, 3), posenet_lab.models.uncertainty
blocks:
  - kind: conv
    channels: [32, 96, 256]
    kernels: [9, 5, 3]
    strides: [8, 4, 2]
    repeat: 4
