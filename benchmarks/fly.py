"""The network along a flight: ``python -m benchmarks.fly [--model icstn3] [--minutes 1,10] [--fps 30]``.

Frames per second of ``posenet_lab.flight.run_flight`` (reading a frame, undistorting the UZH-FPV fisheye
640 x 480 into the network's 320 x 224 camera, the attitude's pair input, the network at batch 1, the
bookkeeping) against real time (``--fps``), and the peak memory it adds for flights of each length (it must not
grow with the flight). The reference measured in the same run: the network alone on the same number of
ready-made pairs, batch 1. Frames are PNG-encoded in memory and decoded per frame (disk reads left out: they
depend on the disk, not on this code). Attitude: Madgwick over the flight's IMU (timed separately).
"""

from __future__ import annotations

import argparse
import json
import resource
import threading
import time
from pathlib import Path

import cv2
import numpy as np
import psutil
import torch
from hydra.utils import instantiate

from posenet_lab.configs import compose
from posenet_lab.flight import build_attitude, run_flight
from posenet_lab.geometry import Intrinsics
from posenet_lab.models.deploy import example_inputs
from posenet_lab.sequences import CameraModel, Frames, ImuSamples, Sequence

UZH_CAM0 = CameraModel(640, 480, 275.46015578667294, 274.9948095922592, 315.958384100568, 242.7123497822731,
                       "equidistant", (-6.545154718304953e-06, -0.010379525898159981, 0.014935312423953146,
                                       -0.005639061406567785))


def synthetic_flight(frames: int, fps: float, imu_hz: float = 200.0) -> Sequence:
    """A hovering flight whose frames are a few PNG images reused (decoded anew each time)."""
    rng = np.random.default_rng(0)
    encoded = [cv2.imencode(".png", cv2.GaussianBlur(rng.integers(0, 255, (480, 640), dtype=np.uint8), (5, 5), 2))[1]
               for _ in range(8)]
    t = np.arange(frames) / fps

    def load(index: int) -> np.ndarray:
        return cv2.imdecode(encoded[index % len(encoded)], cv2.IMREAD_GRAYSCALE)

    t_imu = np.arange(int(frames / fps * imu_hz) + 2) / imu_hz
    gyro = np.tile([0.01, -0.02, 0.1], (len(t_imu), 1))
    accel = np.tile([0.0, 0.0, -9.81], (len(t_imu), 1))
    cam_T_imu = np.eye(4)
    return Sequence("synthetic", Path("."), "memory", Frames(t, load, [f"frame {i}" for i in range(frames)]),
                    UZH_CAM0, cam_T_imu, imu_frame="frd", load_imu=lambda: ImuSamples(t_imu, gyro, accel))


class PeakRss:
    """The largest resident set size seen while the block runs (sampled every 20 ms)."""

    def __enter__(self):
        self.process, self.peak, self.running = psutil.Process(), 0, True
        self.start = self.process.memory_info().rss

        def sample():
            while self.running:
                self.peak = max(self.peak, self.process.memory_info().rss)
                time.sleep(0.02)

        self.thread = threading.Thread(target=sample, daemon=True)
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.running = False
        self.thread.join()
        self.peak = max(self.peak, self.process.memory_info().rss)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--model", default="icstn3")
    parser.add_argument("--minutes", default="1,10", help="flight lengths, comma-separated")
    parser.add_argument("--fps", type=float, default=30.0)
    parser.add_argument("--out", default="outputs/benchmarks/fly.json")
    args = parser.parse_args()
    net = instantiate(compose("train", [f"model={args.model}"]).model).eval()
    target = Intrinsics()

    def network(img1, img2, pair_u8, pose, K):
        return net(img1, img2, pose)[0].numpy(), True

    rows = {}
    for minutes in (float(m) for m in args.minutes.split(",")):
        frames = int(minutes * 60 * args.fps)
        sequence = synthetic_flight(frames, args.fps)
        start = time.perf_counter()
        attitude = build_attitude("madgwick").estimate(sequence)
        attitude_s = time.perf_counter() - start
        cam_R_world = attitude.at(sequence.frames.t)
        with torch.inference_mode(), PeakRss() as memory:
            start = time.perf_counter()
            run_flight(sequence, cam_R_world, {"network": network}, target)
            seconds = time.perf_counter() - start
        img1, img2, pose = example_inputs(net, batch=1)
        with torch.inference_mode():
            start = time.perf_counter()
            for _ in range(min(frames - 1, 600)):
                net(img1, img2, pose)
            bare = min(frames - 1, 600) / (time.perf_counter() - start)
        rows[f"{minutes:g} min"] = {
            "frames": frames, "fly_frames_per_s": (frames - 1) / seconds, "real_time_fps": args.fps,
            "reference_network_alone_pairs_per_s": bare, "attitude_s": attitude_s,
            "added_peak_rss_mb": (memory.peak - memory.start) / 2**20,
        }
        r = rows[f"{minutes:g} min"]
        print(f"{minutes:g} min ({frames} frames): fly {r['fly_frames_per_s']:.1f} frames/s vs real time "
              f"{args.fps:g} (network alone, same run: {bare:.1f} pairs/s); Madgwick {attitude_s:.1f} s; "
              f"memory added {r['added_peak_rss_mb']:.1f} MB")
    rows["max_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    rows["torch_threads"] = torch.get_num_threads()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(rows, indent=2) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
