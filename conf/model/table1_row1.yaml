# Paper Table I row 1: SfMLearner's pose network (Zhou et al. 2017), one block, 8 conv / 7,5 / 2,2.
# 7 strided 3x3+ convolutions and a 1x1 convolution averaged over the map (SfMLearner's head); widths as SfMLearner.
_target_: posenet_lab.models.PoseNet
_convert_: all
name: table1_row1
image_size: [224, 320]
downsample: bilinear
share: none
extractor: null
intrinsics: null
uncertainty: none    # none | gaussian | laplace: a second output sigma (B, 3), posenet_lab.models.uncertainty
blocks:
  - kind: conv
    channels: [16, 32, 64, 128, 256, 256, 256]
    kernels: [7, 5, 3, 3, 3, 3, 3]
    strides: [2, 2, 2, 2, 2, 2, 2]
    head: mean
