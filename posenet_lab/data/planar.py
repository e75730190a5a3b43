"""The published PoseNet_Planar folder layout: ``<split>/<group>/<name>-img_1.png``, ``<name>-img_2.png``
(8-bit grey) and ``<name>-absolutePose.txt`` (four rows ``roll pitch yaw x y z``: image 1 start, image 1 end,
image 2 start, image 2 end)."""

from __future__ import annotations

import re
from pathlib import Path

import cv2
import numpy as np

POSE_SUFFIX = "-absolutePose.txt"


FILE_SUFFIXES = ("-img_1.png", "-img_2.png", POSE_SUFFIX)


def find_pairs(root: str | Path, skip_incomplete: bool = False) -> list[Path]:
    """Sorted base paths (``.../<name>``) of every complete pair below ``root``, recursively.

    A pair with one or two of its three files missing is an error naming it, unless ``skip_incomplete``.
    """
    root = Path(root)
    if not root.is_dir():
        raise FileNotFoundError(f"PoseNet_Planar folder {str(root)!r} does not exist")
    present: dict[Path, set[str]] = {}
    for suffix in FILE_SUFFIXES:
        for path in root.rglob(f"*{suffix}"):
            present.setdefault(Path(str(path)[: -len(suffix)]), set()).add(suffix)
    complete = [b for b, found in present.items() if len(found) == len(FILE_SUFFIXES)]
    incomplete = sorted(b for b, found in present.items() if len(found) < len(FILE_SUFFIXES))
    if incomplete and not skip_incomplete:
        first = incomplete[0]
        missing = ", ".join(f"{first.name}{s}" for s in FILE_SUFFIXES if s not in present[first])
        raise ValueError(
            f"{str(root)!r}: {len(incomplete)} incomplete PoseNet_Planar pair(s); the first, {str(first)!r}, lacks "
            f"{missing}. Restore the files, or pass skip_incomplete=true (data.skip_incomplete=true for train and "
            "evaluate) to leave such pairs out"
        )
    if not complete:
        raise ValueError(f"{str(root)!r} holds no PoseNet_Planar pair (<name>{POSE_SUFFIX} with -img_1/-img_2.png)")
    return sorted(complete)


def pair_files(folder: Path) -> list[Path]:
    """The files of this layout directly in ``folder`` (images and pose files), nothing else."""
    return sorted(p for p in folder.iterdir() if p.is_file() and p.name.endswith(FILE_SUFFIXES))


def read_pair(base: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``img1, img2`` as ``(H, W)`` uint8 and ``poses (4, 6)`` float64 of one pair."""
    images = []
    for k in (1, 2):
        path = f"{base}-img_{k}.png"
        image = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
        if image is None:
            raise ValueError(f"cannot read image {path!r}")
        images.append(image)
    if images[0].shape != images[1].shape:
        raise ValueError(f"{base}: img_1 is {images[0].shape} but img_2 is {images[1].shape}")
    try:
        poses = np.loadtxt(f"{base}{POSE_SUFFIX}", dtype=np.float64, ndmin=2)
    except ValueError as err:
        raise ValueError(f"cannot parse {base}{POSE_SUFFIX}: {err}") from err
    if poses.shape != (4, 6):
        raise ValueError(f"{base}{POSE_SUFFIX} must hold 4 rows of 6 numbers, got shape {poses.shape}")
    return images[0], images[1], poses


def safe_name(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "-", text).strip("-")


def write_pair(folder: Path, name: str, img1: np.ndarray, img2: np.ndarray, poses: np.ndarray) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for k, image in ((1, img1), (2, img2)):
        if not cv2.imwrite(str(folder / f"{name}-img_{k}.png"), image):
            raise OSError(f"cannot write {folder / f'{name}-img_{k}.png'}")
    np.savetxt(folder / f"{name}{POSE_SUFFIX}", poses, fmt="%.9f")
