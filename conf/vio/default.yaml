# The VIO filter's settings (posenet_lab.vio), shared by python -m posenet_lab.vio and posenet_lab.vio.closed_loop.
backend: torchscript   # the network's exported form: torchscript (LibTorch's, as the paper flew) | onnx
drag_per_s: 0.3        # linear rotor drag over mass, 1/s (python -m posenet_lab.vio.drag sequence=DIR identifies it)
init: rest             # rest: zero velocity, height from the first range reading | truth: the ground truth's state
init_velocity_std: 3.0 # m/s: a flight may start at speed; a small value makes the gate refuse the first updates
init_height_std: 0.1   # m
gate_probability: 0.999  # chi-square gate of every update; rejected updates are counted in metrics.json
noise:                 # standard deviations
  velocity: 0.3        # process, m/s per sqrt(s)
  height: 0.05         # process, m per sqrt(s)
  accel: 0.1           # accelerometer x / y against the drag model, m/s^2
  range: 0.02          # range finder, m
  # vision t (distance-scaled), one number or one per camera axis: the cpu_reference network's error with the filter's
  # prior on the first 30 s of flight3 (0.0008, 0.0017, 0.0018), rounded; a network with an uncertainty head gives its own
  translation: [0.001, 0.0015, 0.002]
