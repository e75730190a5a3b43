# Not in the paper: Table I row 6 (3 blocks, 5 layers / 7,5 / 4,2) with MobileNet style depthwise-separable
# layers (kind separable: depthwise kxk stride s + pointwise 1x1, 10 convolutions per block, no batch norm).
_target_: posenet_lab.models.PoseNet
_convert_: all
name: icstn3_separable
image_size: [224, 320]
downsample: bilinear
share: none
extractor: null
intrinsics: null
uncertainty: none    # none | gaussian | laplace: a second output sigma (B, 3), posenet_lab.models.uncertainty
blocks:
  - kind: separable
    channels: [16, 32, 64, 128, 256]
    kernels: [7, 5, 3, 3, 3]
    strides: [4, 2, 2, 2, 2]
    repeat: 3
