"""What the folder readers share: image loading, the resolution check, velocities from positions."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np

from ..sequence import CameraModel, SequenceError


def to_grey(image: np.ndarray) -> np.ndarray:
    """An image as ``(H, W) uint8`` grey: colour (BGR, BGRA) converted, 16-bit scaled down."""
    if image.ndim == 3:
        image = cv2.cvtColor(image, cv2.COLOR_BGRA2GRAY if image.shape[2] == 4 else cv2.COLOR_BGR2GRAY)
    if image.dtype == np.uint16:
        image = (image >> 8).astype(np.uint8)
    return image


def image_loader(paths: list[Path], names: list[str]) -> Callable[[int], np.ndarray]:
    """``index -> (H, W) uint8`` grey image; an unreadable or truncated file names the list entry."""

    def load(index: int) -> np.ndarray:
        image = cv2.imread(str(paths[index]), cv2.IMREAD_UNCHANGED)
        if image is None:
            raise SequenceError(f"{names[index]}: image {str(paths[index])!r} is missing, truncated or not an image")
        return to_grey(image)

    return load


def check_resolution(load: Callable[[int], np.ndarray], camera: CameraModel, calibration: Path | str) -> None:
    """The first image must have the calibration's resolution (a calibration of another camera otherwise)."""
    height, width = load(0).shape[:2]
    if (width, height) != (camera.width, camera.height):
        raise SequenceError(f"{calibration}: the calibration's resolution {camera.width}x{camera.height} does not "
                            f"match the images ({width}x{height})")


def with_resolution_check(load: Callable[[int], np.ndarray], camera: CameraModel, calibration: Path | str,
                          names: list[str]) -> Callable[[int], np.ndarray]:
    """``load`` that refuses any frame of another size than the calibration's (naming the frame and the
    calibration file), as :func:`check_resolution` does for the first frame when the sequence is opened."""

    def load_checked(index: int) -> np.ndarray:
        image = load(index)
        height, width = image.shape[:2]
        if (width, height) != (camera.width, camera.height):
            raise SequenceError(f"{names[index]}: the image is {width}x{height}, not the resolution "
                                f"{camera.width}x{camera.height} of the calibration {calibration}")
        return image

    return load_checked


# How complete image files end: PNG's IEND chunk (with its CRC), JPEG's end-of-image marker.
FILE_ENDINGS = {".png": (b"IEND\xaeB`\x82", 8), ".jpg": (b"\xff\xd9", 2), ".jpeg": (b"\xff\xd9", 2)}


def check_files_exist(paths: list[Path], names: list[str]) -> None:
    """Every listed image must exist and end as a complete file of its kind does (a truncated copy is found when
    the sequence is opened, before any output is written, by reading a few bytes of each file)."""
    for path, name in zip(paths, names):
        if not path.is_file():
            raise SequenceError(f"{name}: image {str(path)!r} does not exist")
        ending = FILE_ENDINGS.get(path.suffix.lower())
        if ending is not None:
            marker, size = ending
            with open(path, "rb") as handle:
                handle.seek(0, 2)
                length = handle.tell()
                handle.seek(max(0, length - size))
                if handle.read(size) != marker:
                    raise SequenceError(f"{name}: image {str(path)!r} is truncated ({length} bytes, no end marker)")


def velocity_from_positions(t: np.ndarray, position: np.ndarray, window_s: float = 0.05) -> np.ndarray:
    """World velocity ``(N, 3)`` by central differences of ``position (N, 3)`` at times ``t``, smoothed by a
    centred moving average of about ``window_s`` (motion capture positions are noisy at the millimetre)."""
    from scipy.ndimage import uniform_filter1d

    velocity = np.gradient(position, t, axis=0)
    if len(t) > 2 and window_s > 0:
        samples = max(1, int(round(window_s / float(np.median(np.diff(t))))))
        if samples > 1:
            velocity = uniform_filter1d(velocity, size=samples, axis=0, mode="nearest")
    return velocity


def rigid(matrix, where: str) -> np.ndarray:
    """A 4 x 4 rigid transform from nested lists or a flat 16-list; its rotation must be orthonormal."""
    m = np.asarray(matrix, dtype=np.float64).reshape(4, 4)
    rotation = m[:3, :3]
    if not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-4) or np.linalg.det(rotation) < 0:
        raise SequenceError(f"{where}: not a rigid transform (its rotation is not orthonormal)")
    if not np.allclose(m[3], [0, 0, 0, 1]):
        raise SequenceError(f"{where}: the last row of a rigid transform must be [0, 0, 0, 1]")
    return m
