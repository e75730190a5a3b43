"""The generation pipeline behind ``python -m data_gen.generate``: worker processes, chunks, and the resumable
native store; a killed run, started again with the same config, finishes with every sample exactly once."""

from __future__ import annotations

import logging
import multiprocessing as mp
import os
import signal
import time
from pathlib import Path

import cv2
import torch
from omegaconf import DictConfig
from tqdm import tqdm

from posenet_lab.cli import check_writable
from posenet_lab.data import store
from posenet_lab.machine import usable_cores

from .config import identity, intrinsics_of, kill_after_chunks, validate
from .pairs import generate_in_worker, init_worker
from .textures import build_texture_source

log = logging.getLogger(__name__)

# With workers=null (every core), fewer pending pairs than this are generated in this process: a spawned worker
# takes about 5 s to start (imports, textures), which one process spends on about 170 pairs of data_gen=paper.
IN_PROCESS_BELOW_PAIRS = 256


def worker_count(requested: int | None, chunks: int, todo: int) -> int:
    """Generator processes: ``requested`` (``workers=``) or, with ``workers=null``, every core this process may run
    on (its affinity: a container's, SLURM's or ``taskset``'s, not the machine's count), at most one per pending
    chunk; with ``workers=null`` and fewer than ``IN_PROCESS_BELOW_PAIRS`` pending pairs, this process alone."""
    if requested is None and todo < IN_PROCESS_BELOW_PAIRS:
        return 1  # starting worker processes (about 5 s) would cost more than it saves
    return min(int(requested or usable_cores()), max(1, chunks))


def kill_run() -> None:
    """Fault injection (``kill_after_chunks``): SIGKILL the worker processes, then this process. Nothing runs
    after it (no ``finally``, no summary), exactly as after ``kill -9`` or the out-of-memory killer."""
    for child in mp.active_children():
        os.kill(child.pid, signal.SIGKILL)
    os.kill(os.getpid(), signal.SIGKILL)


def generate(cfg: DictConfig) -> dict:
    """Validate ``cfg``, then generate (or finish) the data set at ``cfg.out``; returns the run's summary."""
    num_pairs = validate(cfg)
    kill_after = kill_after_chunks(cfg)
    textures = build_texture_source(cfg.textures, int(cfg.seed))  # fails early on a bad texture folder
    config, config_hash = identity(cfg, num_pairs)
    check_writable(Path(str(cfg.out)), "out")  # a read-only folder fails here, naming it
    with store.writer_lock(cfg.out):  # one writer per data set: a second run on the same out= is refused
        return _fill(cfg, num_pairs, kill_after, textures, config, config_hash)


def open_output(cfg: DictConfig, num_pairs: int, config: dict, config_hash: str):
    """Create or resume the data set at ``cfg.out`` for ``num_pairs`` pairs of ``cfg``'s camera (a zarr group)."""
    intrinsics = intrinsics_of(cfg.data_gen)
    return store.create_or_resume(
        cfg.out, config, config_hash, num_pairs, int(cfg.chunk_size), (intrinsics.height, intrinsics.width),
        {k: getattr(intrinsics, k) for k in ("fx", "fy", "cx", "cy")}, bool(cfg.overwrite),
    )


def _fill(cfg: DictConfig, num_pairs: int, kill_after, textures, config: dict, config_hash: str) -> dict:
    """Create or resume the data set at ``cfg.out`` and generate its pending chunks (under the writer lock)."""
    chunk_size = int(cfg.chunk_size)
    group = open_output(cfg, num_pairs, config, config_hash)
    chunks = store.pending_chunks(group)
    work = [range(c * chunk_size, min((c + 1) * chunk_size, num_pairs)) for c in chunks]
    todo = sum(len(w) for w in work)
    workers = worker_count(cfg.workers, len(work), todo)

    start_time = time.perf_counter()
    bar = tqdm(total=num_pairs, initial=num_pairs - todo, unit="pair", disable=not cfg.progress, smoothing=0.1,
               desc=f"generating {cfg.split} pairs into {cfg.out}")
    if workers == 1:
        # In this process: keep its thread settings for whatever runs after the generation (e.g. training).
        threads = (torch.get_num_threads(), cv2.getNumThreads())
        init_worker(cfg, textures)
        results = map(generate_in_worker, work)
        pool = None
    else:
        pool = mp.get_context("spawn").Pool(workers, initializer=init_worker, initargs=(cfg, textures))
        results = pool.imap_unordered(generate_in_worker, work)
    first_chunk = None  # (time, pairs) when the first chunk arrived: the steady rate excludes worker start-up
    finished = False
    try:
        for written, result in enumerate(results, start=1):  # each result arrives once its chunk is written
            if first_chunk is None:
                first_chunk = (time.perf_counter(), result.pairs)
            bar.update(result.pairs)
            if written == kill_after:
                kill_run()
        finished = True
    finally:
        bar.close()
        if pool is None:
            torch.set_num_threads(threads[0])
            cv2.setNumThreads(threads[1])
        if pool is not None:
            if finished:
                pool.close()
            else:
                pool.terminate()
            pool.join()
    end_time = time.perf_counter()
    elapsed = end_time - start_time
    steady = None
    if first_chunk is not None and todo > first_chunk[1] and end_time > first_chunk[0]:
        steady = round((todo - first_chunk[1]) / (end_time - first_chunk[0]), 2)

    logs, unlogged = store.read_chunk_logs(group)  # the whole data set's counts, resumed or not
    rejected = sum(log["rejected_texture_poor"] for log in logs)
    horizon = sum(log["rejected_horizon"] for log in logs)
    skipped: dict[str, set[str]] = {}
    for log in logs:
        for reason, paths in log["skipped_texture_files"].items():
            skipped.setdefault(reason, set()).update(paths)
    skipped_counts = {reason: len(paths) for reason, paths in sorted(skipped.items())}
    summary = {
        "out": str(cfg.out),
        "num_pairs": num_pairs,
        "generated_now": todo,
        "already_done": num_pairs - todo,
        "seconds": round(elapsed, 2),
        "pairs_per_s": round(todo / elapsed, 2) if todo and elapsed > 0 else None,
        "steady_pairs_per_s": steady,
        "workers": workers,
        "rejected_texture_poor": rejected,
        "rejected_horizon": horizon,
        "skipped_texture_files": skipped_counts,  # distinct files per reason, over the whole data set
        "chunks_without_log": unlogged,  # chunks written by a version without chunk logs: not in the counts
    }
    group.attrs["summary"] = summary
    print(
        f"data_gen: {num_pairs} pairs in {summary['out']} ({todo} generated now, {num_pairs - todo} already done) "
        f"in {elapsed:.1f} s ({summary['pairs_per_s']} pairs/s, {workers} workers); rejected texture-poor: "
        f"{rejected}; horizon in view: {horizon}; skipped texture files: {skipped_counts or 0}"
        + (f" (not counted: {unlogged} chunks written by an older version)" if unlogged else "")
    )
    return summary
