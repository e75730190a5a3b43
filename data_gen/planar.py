"""The published PoseNet_Planar folder layout: ``<split>/<group>/<name>-img_1.png``, ``<name>-img_2.png``
(8-bit grey) and ``<name>-absolutePose.txt`` (four rows ``roll pitch yaw x y z``: image 1 start, image 1 end,
image 2 start, image 2 end)."""

from __future__ import annotations

import re
from pathlib import Path

import cv2
import numpy as np

POSE_SUFFIX = "-absolutePose.txt"


def find_pairs(root: str | Path) -> list[Path]:
    """Sorted base paths (``.../<name>``) of every complete pair below ``root``, recursively."""
    root = Path(root)
    if not root.is_dir():
        raise FileNotFoundError(f"PoseNet_Planar folder {str(root)!r} does not exist")
    bases = [Path(str(p)[: -len(POSE_SUFFIX)]) for p in root.rglob(f"*{POSE_SUFFIX}")]
    complete = [b for b in bases if Path(f"{b}-img_1.png").is_file() and Path(f"{b}-img_2.png").is_file()]
    if not complete:
        raise ValueError(f"{str(root)!r} holds no PoseNet_Planar pair (<name>{POSE_SUFFIX} with -img_1/-img_2.png)")
    return sorted(complete)


def pair_files(folder: Path) -> list[Path]:
    """The files of this layout directly in ``folder`` (images and pose files), nothing else."""
    suffixes = ("-img_1.png", "-img_2.png", POSE_SUFFIX)
    return sorted(p for p in folder.iterdir() if p.is_file() and p.name.endswith(suffixes))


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
