# Paper Table I row 3: pre-activation ResNet style block (He et al. 2016), one block, 21 conv / 3,3 / 2,2.
# The paper gives no layout: stem 16, 48; residual units [1, 2, 2, 0, 2] at widths [48, 96, 96, 96, 96], strided transitions, 160 out (reproduces 1.477M, RF 975).
_target_: posenet_lab.models.PoseNet
_convert_: all
name: table1_row3
image_size: [224, 320]
downsample: bilinear
share: none
extractor: null
intrinsics: null
uncertainty: none    # none | gaussian | laplace: a second output sigma (B, 3), posenet_lab.models.uncertainty
blocks:
  - kind: residual
    stem_channels: [16, 48]
    stem_strides: [2, 2]
    widths: [48, 96, 96, 96, 96]
    units: [1, 2, 2, 0, 2]
    out_channels: 160
