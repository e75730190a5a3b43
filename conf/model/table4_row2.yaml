# Paper Table IV row 2: tilt head, the ResNet block of Table I row 3 predicting camera 1's roll and pitch.
# Input: image 1 and image 2 derotated by the IMU's relative rotation; supervised by the tilt (loss=tilt).
_target_: posenet_lab.models.TiltNet
_convert_: all
name: table4_row2
image_size: [224, 320]
intrinsics: null
block:
  kind: residual
  stem_channels: [16, 48]
  stem_strides: [2, 2]
  widths: [48, 96, 96, 96, 96]
  units: [1, 2, 2, 0, 2]
  out_channels: 160
