# Paper Table IV row 1: tilt head, the DenseNet block of Table I row 2 predicting camera 1's roll and pitch.
# Input: image 1 and image 2 derotated by the IMU's relative rotation; supervised by the tilt (loss=tilt).
_target_: posenet_lab.models.TiltNet
_convert_: all
name: table4_row1
image_size: [224, 320]
intrinsics: null
block:
  kind: dense
  stem_channels: [16, 32, 32]
  stem_strides: [2, 2, 1]
  stage_channels: [48, 64, 80, 96, 128]
  stage_convs: 3
