"""The native on-disk format: one zarr v3 group per data set, chunked and compressed.

Arrays (``N`` pairs, chunked along the first axis by ``chunk_size``)::

    img1, img2        (N, H, W)  uint8   blurry grey images
    poses             (N, 4, 6)  float64 image 1 start / end, image 2 start / end: [roll, pitch, yaw, x, y, z]
    velocity_heading  (N, 3)     float64 distance-scaled velocity in the heading frame, 1/s
    body_rates        (N, 3)     float64 rad/s
    exposure_s        (N,)       float64
    renders           (N, 2)     int32   renders integrated per image
    mean_gradient     (N, 2)     float32 texture measure of both images
    seed_key          (N, 4)     int64   [seed, split stream, index, attempt]: reproduces the sample
    texture           (N,)       str     texture source of each plane
    chunk_log         (chunks,)  str     per chunk, JSON: its rejected draws and the texture files it skipped
    done              (N,)       bool    written last, per chunk: a chunk is complete when its flags are set

Attributes: ``format``, ``format_version``, ``package_version``, ``config`` (the resolved generation config),
``config_hash``, ``num_pairs``, ``chunk_size``, ``image_size`` ``[H, W]``, ``intrinsics`` and, once complete,
``summary`` (its counts come from every chunk's ``chunk_log``, so a resumed run reports the whole data set).
Many DataLoader workers can read it at once; any zarr store (local, shared, object) works.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import zarr
from zarr.codecs import BloscCodec

from posenet_lab import __version__

FORMAT = "posenet_lab.native"
FORMAT_VERSION = 1

_ARRAYS = {
    "poses": ((4, 6), "float64"),
    "velocity_heading": ((3,), "float64"),
    "body_rates": ((3,), "float64"),
    "exposure_s": ((), "float64"),
    "renders": ((2,), "int32"),
    "mean_gradient": ((2,), "float32"),
    "seed_key": ((4,), "int64"),
}


# Arrays written with the Blosc codec, and their number of dimensions (the chunk files' paths depend on it).
BLOSC_ARRAYS = {"img1": 3, "img2": 3, **{name: 1 + len(shape) for name, (shape, _) in _ARRAYS.items()}}
_BLOSC_HEADER = 16  # Blosc1 frame header: version, versionlz, flags, typesize, nbytes, blocksize, cbytes (uint32 LE)


def config_digest(config: dict) -> str:
    """Short stable hash of a JSON-able config: two data sets with the same digest hold the same bytes."""
    return hashlib.sha256(json.dumps(config, sort_keys=True).encode()).hexdigest()[:16]


class DatasetError(ValueError):
    """A data set folder that is missing, of another format, or made with another config."""


class CorruptChunkError(DatasetError):
    """A chunk file whose length is not the one its own header states (a truncated or damaged copy)."""


def chunk_file(root: str | Path, array: str, chunk: int) -> Path:
    """The file of chunk ``chunk`` (along the pairs) of ``array`` in a local data set (zarr v3's ``c/...`` keys)."""
    return Path(root, array, "c", str(chunk), *["0"] * (BLOSC_ARRAYS[array] - 1))


def check_chunk(root: str | Path, array: str, chunk: int) -> None:
    """Check a Blosc chunk file against its header before anything decodes it.

    Blosc trusts the lengths in its header: a truncated chunk (a copy cut short) can crash the whole process
    inside the decoder instead of raising. A chunk that was never written is fine (zarr reads its fill value).

    Raises:
        CorruptChunkError: naming the file, the array and both lengths.
    """
    path = chunk_file(root, array, chunk)
    try:
        size = path.stat().st_size
    except FileNotFoundError:
        return
    with open(path, "rb") as file:
        header = file.read(_BLOSC_HEADER)
    stated = int.from_bytes(header[12:16], "little") if len(header) == _BLOSC_HEADER else None
    if stated != size:
        raise CorruptChunkError(
            f"chunk {str(path)!r} of array {array!r} is corrupt: the file holds {size} bytes but its header says "
            f"{stated if stated is not None else 'nothing (shorter than a header)'}; copy the data set again or "
            "generate it anew (python -m data_gen.verify root=... lists every bad chunk)"
        )


@contextmanager
def writer_lock(root: str | Path):
    """Hold ``.<name>.lock`` beside the data set while writing it; a lock of a live process is an error naming
    it, one left by a process that died (killed, out of memory) is taken over.

    Raises:
        DatasetError: another live process writes ``root``.
    """
    root = Path(root)
    lock = root.parent / f".{root.name}.lock"
    try:
        lock.parent.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise _unwritable(root, error) from None
    while True:
        try:
            descriptor = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            owner = _lock_owner(lock)
            if owner is None and _age_s(lock) < 5.0:  # just created: its writer is about to write its pid
                time.sleep(0.05)
                continue
            if owner is not None and owner != os.getpid() and _alive(owner):
                raise DatasetError(
                    f"out={str(root)!r} is being written by process {owner} (lock {str(lock)!r}); wait for it to "
                    "finish, or choose another out= (remove the lock only if that process is gone)"
                ) from None
            lock.unlink(missing_ok=True)  # stale: its writer died
            continue
        with os.fdopen(descriptor, "w") as file:
            file.write(str(os.getpid()))
        break
    try:
        yield
    finally:
        if _lock_owner(lock) == os.getpid():
            lock.unlink(missing_ok=True)


def _unwritable(root: Path, error: OSError) -> DatasetError:
    return DatasetError(f"out={str(root)!r} cannot be written ({error.strerror or error}); choose a writable out=")


def _lock_owner(lock: Path) -> int | None:
    try:
        return int(lock.read_text().strip())
    except (FileNotFoundError, ValueError):
        return None


def _age_s(path: Path) -> float:
    try:
        return time.time() - path.stat().st_mtime
    except FileNotFoundError:
        return 0.0


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # it exists, under another user
    return True


def is_native(root: str | Path) -> bool:
    try:
        return zarr.open_group(str(root), mode="r").attrs.get("format") == FORMAT
    except (FileNotFoundError, zarr.errors.GroupNotFoundError, ValueError, KeyError):
        return False


def open_native(root: str | Path) -> zarr.Group:
    """Open a native data set for reading; a clear error when ``root`` is not one."""
    if not Path(root).exists():
        raise DatasetError(f"data set {str(root)!r} does not exist")
    if not is_native(root):
        raise DatasetError(f"{str(root)!r} is not a {FORMAT} data set (no zarr group with format={FORMAT!r})")
    return zarr.open_group(str(root), mode="r")


def create_or_resume(
    root: str | Path, config: dict, config_hash: str, num_pairs: int, chunk_size: int,
    image_hw: tuple[int, int], intrinsics: dict, overwrite: bool,
) -> zarr.Group:
    """Open ``root`` for writing: a new data set, or the unfinished/finished one made with the same config.

    Raises:
        DatasetError: ``root`` holds a data set made with another config (unless ``overwrite``), or holds
            something that is not a data set of this format (never deleted).
    """
    root = Path(root)
    if root.exists() and any(root.iterdir()):
        if not is_native(root):
            raise DatasetError(
                f"out={str(root)!r} exists and is not a {FORMAT} data set; refusing to write into it "
                "(choose another out= or remove it yourself)"
            )
        group = zarr.open_group(str(root), mode="r+")
        if group.attrs.get("config_hash") == config_hash:
            if "chunk_log" not in group:  # written before chunk logs existed: its old chunks' counts are unknown
                _create_chunk_log(group, num_pairs, chunk_size)
            return group
        if not overwrite:
            raise DatasetError(
                f"out={str(root)!r} holds a data set made with another config (hash {group.attrs.get('config_hash')}"
                f", this one {config_hash}); pass overwrite=true to replace it or choose another out="
            )
        # overwrite: delete what this format wrote (its arrays and zarr.json), not other files in the folder
        for name in list(group.keys()):
            shutil.rmtree(root / name, ignore_errors=True)
        (root / "zarr.json").unlink(missing_ok=True)
    try:
        group = zarr.open_group(str(root), mode="a")  # "w" would empty the whole folder
        height, width = image_hw
        # zstd level 1: level 3 packs these noisy grey images no smaller (ratio 1.54 either way) and takes 1.6x longer
        compressor = BloscCodec(cname="zstd", clevel=1, shuffle="bitshuffle")
        for name in ("img1", "img2"):
            group.create_array(
                name, shape=(num_pairs, height, width), chunks=(chunk_size, height, width), dtype="uint8",
                compressors=compressor, fill_value=0,
            )
        for name, (shape, dtype) in _ARRAYS.items():
            group.create_array(
                name, shape=(num_pairs, *shape), chunks=(chunk_size, *shape), dtype=dtype, compressors=compressor,
                fill_value=0,
            )
        group.create_array("texture", shape=(num_pairs,), chunks=(chunk_size,), dtype=str)
        _create_chunk_log(group, num_pairs, chunk_size)
        group.create_array("done", shape=(num_pairs,), chunks=(chunk_size,), dtype="bool", fill_value=False)
        group.attrs.update(
            {
                "format": FORMAT,
                "format_version": FORMAT_VERSION,
                "package_version": __version__,
                "config": config,
                "config_hash": config_hash,
                "num_pairs": num_pairs,
                "chunk_size": chunk_size,
                "image_size": [height, width],
                "intrinsics": intrinsics,
            }
        )
    except OSError as error:  # a read-only or full disk: name the setting, not zarr's internals
        raise _unwritable(root, error) from None
    return group


def _create_chunk_log(group: zarr.Group, num_pairs: int, chunk_size: int) -> None:
    """One string per storage chunk, each in its own file: workers writing different chunks never share one."""
    group.create_array("chunk_log", shape=(-(-num_pairs // chunk_size),), chunks=(1,), dtype=str)


def read_chunk_logs(group: zarr.Group) -> tuple[list[dict], int]:
    """The logs (dicts) of the finished chunks, and how many finished chunks have none (an older version wrote
    them)."""
    chunk_size = int(group.attrs["chunk_size"])
    done = group["done"][:]
    logs = group["chunk_log"][:] if "chunk_log" in group else [""] * -(-len(done) // chunk_size)
    finished = [c for c in range(len(logs)) if done[c * chunk_size : (c + 1) * chunk_size].all()]
    known = [json.loads(logs[c]) for c in finished if logs[c]]
    return known, len(finished) - len(known)


def open_for_chunks(root: str | Path) -> zarr.Group:
    """Open an existing data set for :func:`write_chunk` (one writer per chunk, any number of processes)."""
    return zarr.open_group(str(root), mode="r+")


def pending_chunks(group: zarr.Group) -> list[int]:
    """Indices of the chunks whose ``done`` flags are not all set."""
    num_pairs, chunk_size = int(group.attrs["num_pairs"]), int(group.attrs["chunk_size"])
    done = group["done"][:] if num_pairs else np.zeros(0, bool)
    return [c for c in range(-(-num_pairs // chunk_size)) if not done[c * chunk_size : (c + 1) * chunk_size].all()]


def write_chunk(group: zarr.Group, start: int, records, log: dict) -> None:
    """Write consecutive records starting at ``start`` (a chunk's start) and the chunk's ``log``; the ``done``
    flags go last."""
    stop = start + len(records)
    group["img1"][start:stop] = np.stack([r.img1 for r in records])
    group["img2"][start:stop] = np.stack([r.img2 for r in records])
    for name in _ARRAYS:
        group[name][start:stop] = np.stack([np.asarray(getattr(r, name)) for r in records])
    group["texture"][start:stop] = np.array([r.texture for r in records])
    group["chunk_log"][start // int(group.attrs["chunk_size"])] = json.dumps(log, sort_keys=True)
    group["done"][start:stop] = True
