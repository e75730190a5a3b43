"""Real time of the VIO:
``python -m benchmarks.vio --run RUN_DIR --sequence DIR [--frames 300] [--backend torchscript]``.

Time per frame of the whole estimator, the network from its exported form (TorchScript as the paper ran LibTorch, or
ONNX Runtime) plus every filter step between two frames (IMU propagation and accelerometer updates at 200 Hz, range
finder, the network update), next to the frame interval of the sequence. The reference measured in the same run:
the same exported network alone on the same pairs, batch 1. Frames are read and undistorted outside the timing
(disk and decoding depend on the machine, not on this code); the first 10 frames are a warm-up.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch

from posenet_lab.configs import compose
from posenet_lab.flight.attitude import build_attitude
from posenet_lab.methods import MethodSettings, NetworkMethod
from posenet_lab.sequences import open_sequence
from posenet_lab.sequences.undistort import Resampler
from posenet_lab.vio.estimator import run_estimator
from posenet_lab.vio.measurements import measure_with
from posenet_lab.vio.estimator import settings_from

WARMUP = 10


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--run", required=True, help="a training run (RUN_DIR)")
    parser.add_argument("--sequence", required=True, help="a flight with IMU and range finder")
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--backend", default="torchscript", choices=["torchscript", "onnx"])
    parser.add_argument("--out", default="outputs/benchmarks/vio.json")
    args = parser.parse_args()

    cfg = compose("vio", [f"run={args.run}", f"sequence={args.sequence}", f"backend={args.backend}",
                          "out=/tmp/benchmark_vio"])
    settings = settings_from(cfg)
    sequence = open_sequence(args.sequence)
    network = NetworkMethod(MethodSettings.from_config(cfg, Path(args.run), Path(args.out).parent / "vio_work"))
    target = network.camera
    measure = measure_with(network, target.matrix().numpy())
    resample = Resampler(sequence.camera, target)
    frames = [resample(sequence.frames[k]) for k in range(args.frames)]  # read outside the timing
    cache = iter(frames)
    world_R_imu = build_attitude("madgwick").estimate(sequence).at(sequence.imu.t)
    poses = []

    def recording(img1, img2, pose, t_true=None):
        poses.append((img1, img2, pose))
        return measure(img1, img2, pose)

    track = run_estimator("network", sequence, world_R_imu, recording, settings, lambda image: next(cache),
                          (0, args.frames))
    per_frame = (track.measurement_s + track.filter_s)[1 + WARMUP:]
    alone = []
    for img1, img2, pose in poses[WARMUP:]:
        start = time.perf_counter()
        measure(img1, img2, pose)
        alone.append(time.perf_counter() - start)
    interval = float(np.median(np.diff(sequence.frames.t)))
    result = {"backend": args.backend, "frames": len(per_frame), "threads": torch.get_num_threads(),
              "frame_interval_ms": interval * 1e3,
              "vio_ms_per_frame": {"mean": float(per_frame.mean() * 1e3), "median": float(np.median(per_frame) * 1e3),
                                   "p95": float(np.percentile(per_frame, 95) * 1e3)},
              "of_which_filter_ms": float(track.filter_s[1 + WARMUP:].mean() * 1e3),
              "network_alone_ms": {"mean": float(np.mean(alone) * 1e3), "median": float(np.median(alone) * 1e3)}}
    print(f"VIO (network {args.backend} + filter): {result['vio_ms_per_frame']['mean']:.2f} ms/frame mean, "
          f"{result['vio_ms_per_frame']['p95']:.2f} p95 (filter {result['of_which_filter_ms']:.2f}); network alone, "
          f"same run: {result['network_alone_ms']['mean']:.2f} ms; frame interval {interval * 1e3:.1f} ms")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
