"""Data generation speed and memory: ``python -m benchmarks.data_gen [--pairs N] [--workers K]``.

Prints each figure next to a reference measured in the same run:
- the generator's pairs/s with 100 renders per exposure (``data_gen=paper``, every worker), against the bare
  cost of one pair: 200 ``cv2.warpPerspective`` calls of the same sizes, in the same worker processes, in
  rounds alternating with the generator's (``--rounds``), and a whole generation run of ``--pairs`` pairs;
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

from data_gen.config import identity, validate
from data_gen.pipeline import generate, open_output
from data_gen.pairs import PairGenerator, generate_in_worker, init_worker
from data_gen.textures import build_texture_source
from posenet_lab.configs import compose as compose_config
from posenet_lab.machine import usable_cores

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


def _timed_chunk(indices) -> float:
    """Seconds for the generator to generate and write one chunk in this worker (``generate_in_worker``)."""
    start = time.perf_counter()
    generate_in_worker(indices)
    return time.perf_counter() - start


def _round_rate(pool, fn, tasks, pairs_per_task: int) -> float:
    """Pairs/s of the pool in one round: each worker's own pairs over its own seconds, summed (a round's wall
    time would also count the faster worker's wait for the slower one, which a long run never has)."""
    return sum(pairs_per_task / seconds for seconds in pool.map(fn, tasks, chunksize=1))


def interleaved_rates(workers: int, rounds: int, texture_hw: tuple[int, int], out: str) -> tuple[list, list]:
    """Generator and bare-warp pairs/s in alternating rounds of the same worker processes.

    Each generator round gives every worker one storage chunk to generate and write (``generate_in_worker``, the
    generator's own work unit, rejected and redrawn pairs included); each bare round gives every worker as many
    pairs of bare warps. These machines drift by tens of percent within a minute, so a reference timed once,
    before or after, would add its drift to the ratio; alternating rounds of a few seconds see the same machine.

    Returns:
        ``rounds`` generator rates and ``rounds + 1`` bare rates, the bare ones before, between and after them.
    """
    cfg = compose_config("generate", ["data_gen=paper", f"workers={workers}", f"out={out}", "progress=false"])
    chunk = int(cfg.chunk_size)
    num_pairs = cfg.num_pairs = (rounds + 1) * workers * chunk
    config, config_hash = identity(cfg, validate(cfg))
    open_output(cfg, num_pairs, config, config_hash)
    chunks = [range(start, start + chunk) for start in range(0, num_pairs, chunk)]
    bare_tasks = [(chunk, texture_hw)] * workers
    textures = build_texture_source(cfg.textures, int(cfg.seed))
    with mp.get_context("spawn").Pool(workers, initializer=init_worker, initargs=(cfg, textures)) as pool:
        pool.map(_bare_pairs, [(2, texture_hw)] * workers, chunksize=1)  # warm-up
        pool.map(_timed_chunk, chunks[:workers], chunksize=1)  # warm-up: photo loading, first calls
        bare = [_round_rate(pool, _bare_pairs, bare_tasks, chunk)]
        generator = []
        for k in range(1, rounds + 1):
            generator.append(_round_rate(pool, _timed_chunk, chunks[k * workers : (k + 1) * workers], chunk))
            bare.append(_round_rate(pool, _bare_pairs, bare_tasks, chunk))
    return generator, bare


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
    cores = usable_cores()  # this process's affinity: what its workers can run on
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=1000,
                        help="pairs of the end-to-end run (fresh workers, one data set)")
    parser.add_argument("--rounds", type=int, default=8, help="alternating generator and bare rounds for the ratio")
    parser.add_argument("--workers", type=int, default=cores)
    parser.add_argument("--out", default="outputs/benchmarks/data_gen.json")
    args = parser.parse_args()
    cv2.setNumThreads(1)
    torch.set_num_threads(1)
    results: dict = {"workers": args.workers, "cpu_count": os.cpu_count(), "usable_cores": cores}

    full, full_rate = timed_records([], 40)
    # The bare reference warps from a texture of the median size the generator placed.
    texture_hw = tuple(int(v) for v in np.median([r.texture_hw for r in full], axis=0))
    with tempfile.TemporaryDirectory() as tmp:
        generator_rates, bare_rates = interleaved_rates(args.workers, args.rounds, texture_hw, f"{tmp}/rounds")
        cfg = compose_config(
            "generate",
            ["data_gen=paper", f"num_pairs={args.pairs}", f"workers={args.workers}", f"out={tmp}/d", "progress=false"],
        )
        summary = generate(cfg)
    # Each generator round against the mean of the bare rounds just before and just after it.
    ratios = [g / ((b0 + b1) / 2) for g, b0, b1 in zip(generator_rates, bare_rates, bare_rates[1:])]
    rate, bare, ratio = (float(np.median(v)) for v in (generator_rates, bare_rates, ratios))
    # The largest child so far: a generator worker (the bare reference's work holds one texture and one image).
    peak_worker_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    results["bare_texture_hw"] = list(texture_hw)
    results["rounds"] = args.rounds
    results["generator_pairs_per_s"] = round(rate, 2)
    results["bare_warp_pairs_per_s"] = round(bare, 2)
    results["ratio_to_bare"] = round(ratio, 3)
    results["ratio_to_bare_per_round"] = [round(r, 3) for r in ratios]
    results["end_to_end_pairs_per_s"] = summary["pairs_per_s"]
    results["end_to_end_steady_pairs_per_s"] = summary["steady_pairs_per_s"]
    results["paper_train_split_minutes"] = round(82172 / rate / 60, 1)
    results["peak_rss_per_worker_mb"] = round(peak_worker_mb, 1)
    results["rejected_texture_poor"] = summary["rejected_texture_poor"]
    results["rejected_horizon"] = summary["rejected_horizon"]

    adaptive, adaptive_rate = timed_records(["data_gen.blur.adaptive=true"], 40)
    psnrs = ([psnr(f.img1, a.img1) for f, a in zip(full, adaptive)]
             + [psnr(f.img2, a.img2) for f, a in zip(full, adaptive)])
    results["adaptive"] = {
        "full_pairs_per_s_1_worker": round(full_rate, 2),
        "adaptive_pairs_per_s_1_worker": round(adaptive_rate, 2),
        "speedup": round(adaptive_rate / full_rate, 2),
        "mean_renders_per_image": round(float(np.mean([a.renders for a in adaptive])), 1),
        "psnr_db_min": round(min(psnrs), 2),
        "psnr_db_mean": round(float(np.mean(psnrs)), 2),
    }
    _, torch_rate = timed_records(["renderer=torch"], 10)
    results["torch_renderer"] = {"cpu_pairs_per_s_1_worker": round(torch_rate, 2),
                                 "cv2_pairs_per_s_1_worker": round(full_rate, 2)}
    if torch.cuda.is_available():
        _, cuda_rate = timed_records(["renderer=torch", "device=cuda"], 40)
        results["torch_renderer"]["cuda_pairs_per_s_1_worker"] = round(cuda_rate, 2)
        results["torch_renderer"]["cuda_device"] = torch.cuda.get_device_name()

    print(f"data_gen benchmark ({args.workers} workers, {cores} usable cores of {os.cpu_count()})")
    print(f"  generator, data_gen=paper, 100 renders/exposure : {rate:8.2f} pairs/s (median of {args.rounds} rounds "
          f"of one chunk per worker, written)")
    print(f"  bare reference, 200 cv2.warpPerspective / pair  : {bare:8.2f} pairs/s "
          f"(median of {args.rounds + 1} rounds between them; {texture_hw[1]}x{texture_hw[0]} texture)")
    print(f"  ratio, each round against the bare ones around it: {ratio:8.2f} median (rounds "
          f"{min(ratios):.2f}-{max(ratios):.2f}; target >= 0.8)")
    print(f"  end to end, {args.pairs} pairs, fresh workers      : {summary['pairs_per_s']:8.2f} pairs/s "
          f"({summary['steady_pairs_per_s']} after the first chunk)")
    print(f"  paper-scale train split (82,172 pairs)          : {results['paper_train_split_minutes']:8.1f} min "
          "(target < 30)")
    print(f"  peak memory per worker                          : {peak_worker_mb:8.1f} MB (target < 1024)")
    a = results["adaptive"]
    print(f"  adaptive blur, 1 worker                         : {a['adaptive_pairs_per_s_1_worker']:8.2f} pairs/s vs "
          f"{a['full_pairs_per_s_1_worker']:.2f} full ({a['speedup']}x, {a['mean_renders_per_image']} renders/image), "
          f"PSNR min {a['psnr_db_min']} dB mean {a['psnr_db_mean']} dB (target >= 40)")
    t = results["torch_renderer"]
    line = (f"  torch renderer, 1 worker, CPU                   : {t['cpu_pairs_per_s_1_worker']:8.2f} pairs/s "
            f"vs cv2 {t['cv2_pairs_per_s_1_worker']:.2f}")
    if "cuda_pairs_per_s_1_worker" in t:
        line += f"; CUDA ({t['cuda_device']}) {t['cuda_pairs_per_s_1_worker']:.2f} pairs/s"
    print(line)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(results, indent=2) + "\n")
    print(f"  written to {args.out}")


if __name__ == "__main__":
    main()
