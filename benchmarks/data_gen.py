"""Data generation speed and memory: ``python -m benchmarks.data_gen [--pairs N] [--workers K]``.

Prints each figure next to a reference measured in the same run:
- the generator's pairs/s with 100 renders per exposure (``data_gen=paper``, every worker), against the bare
  cost of one pair: 200 ``cv2.warpPerspective`` calls of the same sizes, run in the same number of processes;
- peak memory per worker;
- adaptive blur: speed-up and PSNR against the 100-render images;
- the torch renderer on the CPU (and on CUDA when available), against the cv2 renderer.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import resource
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np
import torch

from data_gen.generate import generate
from data_gen.pairs import PairGenerator
from posenet_lab.configs import compose as compose_config

HEIGHT, WIDTH = 224, 320


def _bare_pairs(args) -> float:
    """Seconds for ``pairs`` pairs' worth of bare warps (200 each) from a texture of ``texture_hw``."""
    pairs, texture_hw = args
    cv2.setNumThreads(1)
    rng = np.random.default_rng(0)
    texture = cv2.GaussianBlur((rng.random(texture_hw) * 255).astype(np.float32), (0, 0), 1.5)
    H = np.array([[0.6, 0.05, 40.0], [-0.04, 0.6, 30.0], [1e-4, -1e-4, 1.0]])
    start = time.perf_counter()
    for _ in range(pairs):
        for _ in range(200):
            cv2.warpPerspective(texture, H, (WIDTH, HEIGHT), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)
    return time.perf_counter() - start


def bare_rate(workers: int, pairs_per_worker: int, texture_hw: tuple[int, int]) -> float:
    with mp.get_context("spawn").Pool(workers) as pool:
        pool.map(_bare_pairs, [(2, texture_hw)] * workers)  # warm-up
        start = time.perf_counter()
        pool.map(_bare_pairs, [(pairs_per_worker, texture_hw)] * workers)
        return workers * pairs_per_worker / (time.perf_counter() - start)


def psnr(a: np.ndarray, b: np.ndarray) -> float:
    mse = np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2)
    return float("inf") if mse == 0 else 10 * np.log10(255.0**2 / mse)


def timed_records(overrides: list[str], count: int):
    generator = PairGenerator(compose_config("generate", ["data_gen=paper", "workers=1"] + overrides))
    generator.generate(range(1000, 1002))  # warm-up (photo loading, first-call costs)
    start = time.perf_counter()
    records = generator.generate(range(count))
    return records.records, count / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=1000, help="pairs generated for the throughput figure")
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    parser.add_argument("--out", default="outputs/benchmarks/data_gen.json")
    args = parser.parse_args()
    cv2.setNumThreads(1)
    torch.set_num_threads(1)
    results: dict = {"workers": args.workers, "cpu_count": os.cpu_count()}

    with tempfile.TemporaryDirectory() as tmp:
        cfg = compose_config(
            "generate",
            ["data_gen=paper", f"num_pairs={args.pairs}", f"workers={args.workers}", f"out={tmp}/d", "progress=false"],
        )
        summary = generate(cfg)
        rate = summary["steady_pairs_per_s"]
        results["generator_pairs_per_s_with_startup"] = summary["pairs_per_s"]
    peak_worker_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    full, full_rate = timed_records([], 40)
    # The bare reference warps from a texture of the median size the generator placed.
    texture_hw = tuple(int(v) for v in np.median([r.texture_hw for r in full], axis=0))
    bare = bare_rate(args.workers, max(20, args.pairs // (4 * args.workers)), texture_hw)
    results["bare_texture_hw"] = list(texture_hw)
    results["generator_pairs_per_s"] = rate
    results["bare_warp_pairs_per_s"] = round(bare, 2)
    results["ratio_to_bare"] = round(rate / bare, 3)
    results["paper_train_split_minutes"] = round(82172 / rate / 60, 1)
    results["peak_rss_per_worker_mb"] = round(peak_worker_mb, 1)
    results["rejected_texture_poor"] = summary["rejected_texture_poor"]
    results["rejected_horizon"] = summary["rejected_horizon"]

    adaptive, adaptive_rate = timed_records(["data_gen.blur.adaptive=true"], 40)
    psnrs = [psnr(f.img1, a.img1) for f, a in zip(full, adaptive)] + [psnr(f.img2, a.img2) for f, a in zip(full, adaptive)]
    results["adaptive"] = {
        "full_pairs_per_s_1_worker": round(full_rate, 2),
        "adaptive_pairs_per_s_1_worker": round(adaptive_rate, 2),
        "speedup": round(adaptive_rate / full_rate, 2),
        "mean_renders_per_image": round(float(np.mean([a.renders for a in adaptive])), 1),
        "psnr_db_min": round(min(psnrs), 2),
        "psnr_db_mean": round(float(np.mean(psnrs)), 2),
    }
    _, torch_rate = timed_records(["renderer=torch"], 10)
    results["torch_renderer"] = {"cpu_pairs_per_s_1_worker": round(torch_rate, 2), "cv2_pairs_per_s_1_worker": round(full_rate, 2)}
    if torch.cuda.is_available():
        _, cuda_rate = timed_records(["renderer=torch", "device=cuda"], 40)
        results["torch_renderer"]["cuda_pairs_per_s_1_worker"] = round(cuda_rate, 2)
        results["torch_renderer"]["cuda_device"] = torch.cuda.get_device_name()

    print(f"data_gen benchmark ({args.workers} workers, {os.cpu_count()} cores)")
    print(f"  generator, data_gen=paper, 100 renders/exposure : {rate:8.2f} pairs/s steady "
          f"({summary['pairs_per_s']} with worker start-up)")
    print(f"  bare reference, 200 cv2.warpPerspective / pair  : {bare:8.2f} pairs/s ({texture_hw[1]}x{texture_hw[0]} texture)  ratio {rate / bare:.2f} (target >= 0.8)")
    print(f"  paper-scale train split (82,172 pairs)          : {results['paper_train_split_minutes']:8.1f} min (target < 30)")
    print(f"  peak memory per worker                          : {peak_worker_mb:8.1f} MB (target < 1024)")
    a = results["adaptive"]
    print(f"  adaptive blur, 1 worker                         : {a['adaptive_pairs_per_s_1_worker']:8.2f} pairs/s vs "
          f"{a['full_pairs_per_s_1_worker']:.2f} full ({a['speedup']}x, {a['mean_renders_per_image']} renders/image), "
          f"PSNR min {a['psnr_db_min']} dB mean {a['psnr_db_mean']} dB (target >= 40)")
    t = results["torch_renderer"]
    line = f"  torch renderer, 1 worker, CPU                   : {t['cpu_pairs_per_s_1_worker']:8.2f} pairs/s vs cv2 {t['cv2_pairs_per_s_1_worker']:.2f}"
    if "cuda_pairs_per_s_1_worker" in t:
        line += f"; CUDA ({t['cuda_device']}) {t['cuda_pairs_per_s_1_worker']:.2f} pairs/s"
    print(line)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(results, indent=2) + "\n")
    print(f"  written to {args.out}")


if __name__ == "__main__":
    main()
