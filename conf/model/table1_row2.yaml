# Paper Table I row 2: DenseNet style block (Huang et al. 2017), one block, 18 conv / 3,3 / 2,2.
# Widths as the published code: stem 16, 32, 32; five dense stages of 3 convs ending at 48, 64, 80, 96, 128.
_target_: posenet_lab.models.PoseNet
_convert_: all
name: table1_row2
image_size: [224, 320]
downsample: bilinear
share: none
extractor: null
intrinsics: null
uncertainty: none    # none | gaussian | laplace: a second output sigma (B, 3), posenet_lab.models.uncertainty
blocks:
  - kind: dense
    stem_channels: [16, 32, 32]
    stem_strides: [2, 2, 1]
    stage_channels: [48, 64, 80, 96, 128]
    stage_convs: 3
