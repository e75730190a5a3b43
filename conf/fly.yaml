# python -m data_gen.simulate flight=<preset> out=DIR [format=euroc|uzh_fpv] [camera=down|tilted45] [seed=S] [duration_s=60]
#
# A simulated flight over a large textured floor: a quadrotor-consistent trajectory (conf/flight/), its IMU, range
# finder and ground truth, and blurry camera frames, written as a EuRoC (mav0/...) or UZH-FPV folder that
# posenet_lab.sequences.open_sequence reads back. Bad settings fail before any work, naming the setting.
defaults:
  - flight: hover
  - textures: embedded   # data_gen's texture sources (conf/textures/): tiles of the floor
  - imu: mems            # the IMU's noise and biases (conf/imu/): mems | ideal (no turn-on bias)
  - sensor: ideal        # the camera's sensor (conf/sensor/): ideal | mynteye_d1000 | random (drawn per flight)
  - world: null          # a floor, light and sensor together (conf/world/): default | arena
  - _self_

out: ???
format: euroc          # euroc: 320 x 224 pinhole (the network camera) | uzh_fpv: 640 x 480 equidistant fisheye
camera: down           # down: optical axis = body down | tilted45: 45 deg forward of body down (UZH-FPV-like)
seed: 0
duration_s: 60.0       # seconds of flight (frames, IMU, ground truth)
start_time_s: 100.0    # the clock's reading at the start (all files share one clock, the IMU's)
overwrite: false       # replace the contents of an existing, non-empty out folder
progress: true

start:
  # Every flight starts still, hovering at the preset's first position and heading for hover_s, then eases into
  # the preset's motion over ramp_s (its speed along the path rising smoothly from 0 to 1, with continuous
  # acceleration and jerk): the seconds at rest in which an attitude filter measures the gyro's bias.
  # hover_s=0 ramp_s=0: the preset's motion from the first sample.
  hover_s: 2.0
  ramp_s: 2.0
  # preset: the preset's heading and directions; random: the whole flight (path and heading) turned about its
  # first position by an angle drawn from seed, so that a reported flight does not start at the yaw an
  # accelerometer-initialised attitude assumes (0)
  heading: preset

vehicle:
  # Linear rotor drag over mass (1/s): the accelerometer's x and y read -drag_per_s times the body velocity, which
  # makes velocity observable from the IMU (posenet_lab.vio). 0 gives a drag-free vehicle (the flights of the
  # Tables V and VI in docs/measurements.md). Identify a real vehicle's with
  # python -m posenet_lab.vio.drag sequence=DIR.
  drag_per_s: 0.3

camera_timing:
  fps: 30.0
  exposure_s: 0.020    # centred on each frame's timestamp; at most 1 / fps

mount:
  lever_arm_m: [0.05, 0.0, 0.02]  # camera centre in the body (IMU) frame, front-right-down, metres

render:
  renders_per_exposure: 20   # renders averaged into one frame, at the midpoints of equal slices of the exposure
  renderer: cv2              # pinhole (euroc): data_gen's cv2 (warpPerspective) or torch (grid_sample) renderer
  device: cpu                # renderer=torch only: cpu | cuda
  max_ray_angle_deg: 85.0    # pinhole: no ray of any frame may meet the floor farther from the nadir (else fail);
                             # fisheye: rays beyond it see a constant grey (walls)
  background_grey: null      # that grey (0..255); null: the floor's mean

floor:
  px_per_m: 100.0            # texture pixels per metre of floor (about 1 px per image px at 1.6 m for euroc)
  tile_px: 256               # side of one texture tile (one draw of the texture source): 2.56 m at 100 px/m
  margin_m: 1.0              # floor beyond the union of every frame's footprint
  max_px: 8192               # largest side of the floor texture; the density is lowered to fit

range_finder:
  rate_hz: 50.0
  noise_m: 0.01              # white noise (standard deviation) of the distance along the body's down axis

limits:                      # feasibility checks of the trajectory, before any work
  min_height_m: 0.3
  max_tilt_deg: 60.0
  min_speed_for_velocity_yaw_m_s: 0.2   # flight.yaw=velocity needs a defined heading all along

euroc:
  width: 320
  height: 224
  intrinsics: {fx: 159.5, fy: 159.5, cx: 159.5, cy: 111.5}   # the network camera (docs/conventions.md)

uzh_fpv:                     # the published UZH-FPV indoor-45 cam0 (Kalibr camchain)
  width: 640
  height: 480
  intrinsics: [275.46015578667294, 274.9948095922592, 315.958384100568, 242.7123497822731]
  distortion_coeffs: [-6.545154718304953e-06, -0.010379525898159981, 0.014935312423953146, -0.005639061406567785]
  timeshift_cam_imu: -0.01484888826656275   # t_imu = t_cam + shift: camera times are written shifted back

hydra:
  run:
    dir: outputs/hydra/${hydra.job.name}/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
