# Paper Table I row 4: 2 blocks, 9 conv / 7,5 / 2,2 (two deeper layers of stride 1, as the paper's notes say).
# The paper gives no widths: 16, 32, 32, 64, 64, 96, 128, 128, 256 reproduce 1.385M; strides 2,2,2,2,2,2,1,2,1 give RF 647.
_target_: posenet_lab.models.PoseNet
_convert_: all
name: table1_row4
image_size: [224, 320]
downsample: bilinear
share: none
extractor: null
intrinsics: null
uncertainty: none    # none | gaussian | laplace: a second output sigma (B, 3), posenet_lab.models.uncertainty
blocks:
  - kind: conv
    channels: [16, 32, 32, 64, 64, 96, 128, 128, 256]
    kernels: [7, 5, 3, 3, 3, 3, 3, 3, 3]
    strides: [2, 2, 2, 2, 2, 2, 1, 2, 1]
    repeat: 2
