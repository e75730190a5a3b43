"""One type for a flight, whatever it was read from: :class:`Sequence`.

Every reader returns one and converts, once, into the project's conventions (``docs/conventions.md``):

- times in seconds on the IMU's clock (camera times shifted by Kalibr's ``timeshift_cam_imu``:
  ``t_imu = t_cam + shift``);
- the world z down (gravity), metres; the floor is the plane ``z = floor_z``;
- rotations ``a_R_b`` map frame ``b``'s coordinates into frame ``a``; the IMU frame is front-right-down where the
  dataset's is known to be front-left-up (the reader says which frame it delivers in ``imu_frame``);
- ``cam_T_imu`` (Kalibr's ``T_cam_imu``): 4 x 4, maps points in the IMU frame into the camera frame.

Frames are read lazily, one image at a time (a 10-minute flight is ~18,000 images); IMU samples and ground
truth are read when first used (a few megabytes even for long flights).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from posenet_lab.geometry.frames import interpolate_rotations

DISTORTIONS = ("none", "radtan", "equidistant")


class SequenceError(ValueError):
    """A sequence that cannot be read as it is (the message names the file and line, or the setting)."""


@dataclass(frozen=True)
class CameraModel:
    """A camera as calibrated: pinhole ``fx, fy, cx, cy`` (pixels) with a distortion model.

    ``distortion``: ``none``, ``radtan`` (OpenCV's / Kalibr's ``k1, k2, p1, p2[, k3]``) or ``equidistant``
    (Kalibr's and ``cv2.fisheye``'s ``k1..k4``).
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    distortion: str = "none"
    coefficients: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        if self.distortion not in DISTORTIONS:
            raise SequenceError(f"camera distortion model {self.distortion!r} is unknown; expected one of "
                                f"{list(DISTORTIONS)}")
        expected = {"none": (0,), "radtan": (4, 5), "equidistant": (4,)}[self.distortion]
        if len(self.coefficients) not in expected:
            raise SequenceError(f"a {self.distortion} camera needs {' or '.join(map(str, expected))} distortion "
                                f"coefficients, got {len(self.coefficients)}")
        not_finite = [f"{name}={value}" for name, value in (("fx", self.fx), ("fy", self.fy), ("cx", self.cx),
                                                             ("cy", self.cy)) if not np.isfinite(value)]
        not_finite += [f"distortion coefficient {k}={c}" for k, c in enumerate(self.coefficients) if not np.isfinite(c)]
        if not_finite:
            raise SequenceError(f"camera calibration {', '.join(not_finite)} is not a finite number")
        if self.width < 2 or self.height < 2 or not (self.fx > 0 and self.fy > 0):
            raise SequenceError(f"camera {self.width}x{self.height} with fx={self.fx}, fy={self.fy} is not valid "
                                "(the image needs at least 2 x 2 pixels and positive focal lengths)")

    def matrix(self) -> np.ndarray:
        """``(3, 3)`` camera matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


@dataclass
class ImuSamples:
    """``t (N,)`` seconds; ``gyro (N, 3)`` rad/s and ``accel (N, 3)`` m/s² (specific force) in the IMU frame."""

    t: np.ndarray
    gyro: np.ndarray
    accel: np.ndarray

    def __len__(self) -> int:
        return len(self.t)

    def between(self, t0: float, t1: float) -> ImuSamples:
        """The samples with ``t0 <= t < t1``."""
        lo, hi = np.searchsorted(self.t, [t0, t1], side="left")
        return ImuSamples(self.t[lo:hi], self.gyro[lo:hi], self.accel[lo:hi])


@dataclass
class GroundTruth:
    """``t (N,)`` seconds; the IMU's ``position (N, 3)`` in the world (z down, metres), ``world_R_imu (N, 3, 3)``
    and ``velocity (N, 3)`` in the world (m/s; differentiated and smoothed where the dataset gives none)."""

    t: np.ndarray
    position: np.ndarray
    world_R_imu: np.ndarray
    velocity: np.ndarray

    def __len__(self) -> int:
        return len(self.t)

    def interpolate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, orientation (:func:`~posenet_lab.geometry.frames.interpolate_rotations`) and velocity at ``t``."""
        t = np.atleast_1d(np.asarray(t, dtype=np.float64))
        if len(self.t) < 2 or t.min() < self.t[0] or t.max() > self.t[-1]:
            raise SequenceError(f"times {t.min():.6f}..{t.max():.6f} s lie outside the ground truth "
                                f"({self.t[0]:.6f}..{self.t[-1]:.6f} s)")
        position = np.stack([np.interp(t, self.t, self.position[:, k]) for k in range(3)], axis=-1)
        velocity = np.stack([np.interp(t, self.t, self.velocity[:, k]) for k in range(3)], axis=-1)
        return position, interpolate_rotations(self.t, self.world_R_imu, t), velocity


@dataclass
class RangeSamples:
    """``t (N,)`` seconds and ``distance (N,)`` metres along the range finder's axis."""

    t: np.ndarray
    distance: np.ndarray


class Frames:
    """The camera images of a sequence, read one at a time.

    Args:
        t: ``(N,)`` frame times in seconds on the IMU's clock.
        load: ``index -> (H, W) uint8`` grey image.
        names: ``(N,)`` what each frame is called in error messages (a file and line, a bag message).
    """

    def __init__(self, t: np.ndarray, load: Callable[[int], np.ndarray], names: list[str]) -> None:
        self.t = np.asarray(t, dtype=np.float64)
        self._load = load
        self.names = names

    def __len__(self) -> int:
        return len(self.t)

    def __getitem__(self, index: int) -> np.ndarray:
        if not -len(self) <= index < len(self):
            raise IndexError(f"frame {index} of {len(self)}")
        return self._load(index % len(self))

    def __iter__(self) -> Iterator[np.ndarray]:
        for i in range(len(self)):
            yield self[i]


@dataclass
class Sequence:
    """A flight: frames, IMU, optional ground truth and range finder, the calibration and the floor.

    Attributes:
        name: the sequence's name (its folder's, usually).
        source: where it was read from.
        format: the reader's name (``euroc``, ``uzh_fpv``, ...).
        frames: the images, lazily.
        camera: the calibrated camera of the images.
        cam_T_imu: ``(4, 4)`` from the IMU frame to the camera frame.
        timeshift_cam_imu: the shift already applied to the frame times (provenance).
        imu_frame: ``frd`` (front-right-down) or ``sensor`` (the dataset's own axes).
        floor_z: the floor plane's world z (metres; the world z points down).
    """

    name: str
    source: Path
    format: str
    frames: Frames
    camera: CameraModel
    cam_T_imu: np.ndarray
    timeshift_cam_imu: float = 0.0
    imu_frame: str = "sensor"
    floor_z: float = 0.0
    load_imu: Callable[[], ImuSamples] | None = field(default=None, repr=False)
    load_ground_truth: Callable[[], GroundTruth] | None = field(default=None, repr=False)
    load_range: Callable[[], RangeSamples] | None = field(default=None, repr=False)

    @cached_property
    def imu(self) -> ImuSamples | None:
        return self.load_imu() if self.load_imu is not None else None

    @cached_property
    def ground_truth(self) -> GroundTruth | None:
        return self.load_ground_truth() if self.load_ground_truth is not None else None

    @cached_property
    def range_finder(self) -> RangeSamples | None:
        return self.load_range() if self.load_range is not None else None

    @property
    def cam_R_imu(self) -> np.ndarray:
        return self.cam_T_imu[:3, :3]

    @property
    def imu_p_cam(self) -> np.ndarray:
        """The camera's centre in the IMU frame (metres)."""
        return -self.cam_R_imu.T @ self.cam_T_imu[:3, 3]

    def camera_poses(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Ground-truth ``cam_R_world (N, 3, 3)`` and camera centres ``(N, 3)`` in the world at times ``t``."""
        if self.ground_truth is None:
            raise SequenceError(f"sequence {self.name!r} ({self.source}) has no ground truth")
        position, world_R_imu, _ = self.ground_truth.interpolate(t)
        cam_R_world = self.cam_R_imu @ world_R_imu.transpose(0, 2, 1)
        centres = position + world_R_imu @ self.imu_p_cam
        return cam_R_world, centres

    def height_above_floor(self, centres: np.ndarray) -> np.ndarray:
        """Distance along the world's z (down) from camera centres ``(N, 3)`` to the floor."""
        return self.floor_z - centres[:, 2]


__all__ = ["CameraModel", "DISTORTIONS", "Frames", "GroundTruth", "ImuSamples", "RangeSamples", "Sequence",
           "SequenceError"]
