# Paper Table I row 5: 3 blocks, 5 conv / 7,5 / 2,2.
# Widths 16, 32, 64, 128, 256 (as the published Table I row 6 block) reproduce 1.367M.
_target_: posenet_lab.models.PoseNet
_convert_: all
name: table1_row5
image_size: [224, 320]
downsample: bilinear
share: none
extractor: null
intrinsics: null
uncertainty: none    # none | gaussian | laplace: a second output sigma (B, 3), posenet_lab.models.uncertainty
blocks:
  - kind: conv
    channels: [16, 32, 64, 128, 256]
    kernels: [7, 5, 3, 3, 3]
    strides: [2, 2, 2, 2, 2]
    repeat: 3
