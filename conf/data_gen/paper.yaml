# The paper's training envelope (section II-C; docs/conventions.md).
name: paper
split_sizes: {train: 82172, val: 9948, test: 30565}

image: {width: 320, height: 224}
intrinsics: {fx: 159.5, fy: 159.5, cx: 159.5, cy: 111.5}   # exact 90° HFOV; the paper rounds to 160/160/160/112

timing:
  dt: 1.0e-4                  # kinematic integration step, s
  fps: 30                     # image 2 starts round(1 / (fps dt)) steps after image 1
  exposure_s: [0.01, 0.01]    # uniform range per pair; round(exposure / dt) renders per image

attitude_deg: {roll: [-25, 25], pitch: [-25, 25], yaw: [-180, 180]}   # camera 1 at the start of image 1
velocity:                     # distance-scaled (1/s), heading frame, constant over the pair
  mode: box                   # box: uniform per axis | norm: uniform direction with a fixed norm
  x: [-7.5, 7.5]
  y: [-7.5, 7.5]
  z: [-3.75, 3.75]
  norm: null
body_rates_deg: {x: [-180, 180], y: [-180, 180], z: [-90, 90]}      # camera frame, deg/s

blur:
  adaptive: false             # true: fewer renders when the motion is small (consecutive renders <= spacing)
  max_render_spacing_px: 0.5

placement:
  # texture pixels per image pixel at camera 1's nadir distance (density = value * fx per metre of height 1)
  texture_px_per_image_px: [0.5, 1.0]
  min_texture_px_per_image_px: 0.25   # a smaller texture is tiled by mirroring rather than magnified further
  max_texture_px: 2048                # density is lowered so that no texture side exceeds this
  # Pairs in which a ray meets the plane farther than this from the nadir are redrawn (horizon in view or
  # nearly): about 2 % of the paper's envelope at 85 deg.
  max_ray_angle_deg: 85

rejection:
  min_mean_gradient: 1.0      # mean Sobel magnitude (grey levels / px) that both images must reach
  max_attempts: 50            # redraws of one sample (texture-poor or unreadable texture) before giving up
