"""UZH-FPV drone racing folders: ``left_images.txt``, ``img/``, ``imu.txt``, ``groundtruth.txt`` and a Kalibr
camchain (``calibration=PATH``, or a ``*camchain*.yaml`` in the folder or beside it).

Conversions, once, here: the IMU's front-left-up axes -> front-right-down (gyro, accelerometer, ``T_cam_imu``,
the ground-truth orientation); the z-up world -> z down; w-last quaternions -> w-first; camera times -> the IMU
clock (``t_imu = t_cam + timeshift_cam_imu``). Ground truth has no velocity: it is differentiated, smoothed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from posenet_lab.geometry.frames import FLU_R_FRD, pose_zup_to_ned, quaternion_to_rotation, quaternion_xyzw_to_wxyz

from ..sequence import Frames, GroundTruth, ImuSamples, Sequence, SequenceError
from ..textio import check_gaps, check_increasing, check_quaternions, numbers, read_table
from . import SEQUENCE_FORMATS
from .calibration import kalibr_camera
from .common import check_files_exist, check_resolution, image_loader, with_resolution_check, velocity_from_positions

FRD_TO_FLU = np.eye(4)
FRD_TO_FLU[:3, :3] = FLU_R_FRD


def find_calibration(root: Path, calibration: str | None) -> Path:
    if calibration:
        return Path(calibration)
    candidates = sorted(root.glob("*camchain*.yaml")) or sorted(root.parent.glob("*camchain*.yaml"))
    if not candidates:
        raise SequenceError(f"{root}: no Kalibr camchain (*camchain*.yaml) in the folder or beside it; set "
                            "sequence_settings.calibration=PATH (UZH-FPV publishes them per camera setup)")
    return candidates[0]


@SEQUENCE_FORMATS.register("uzh_fpv")
class UzhFpvReader:
    """Settings: ``calibration`` (camchain path), ``camera`` (``cam0`` = left), ``max_imu_gap_s``, ``floor_z``
    (the floor's height in the dataset's z-up world, metres), ``velocity_window_s``."""

    @staticmethod
    def detect(root: Path) -> bool:
        return (root / "left_images.txt").is_file() and (root / "imu.txt").is_file()

    def __init__(self, calibration: str | None = None, camera: str = "cam0", max_imu_gap_s: float = 0.05,
                 floor_z: float = 0.0, velocity_window_s: float = 0.05) -> None:
        self.calibration, self.camera = calibration, camera
        self.max_imu_gap_s, self.floor_z, self.velocity_window_s = float(max_imu_gap_s), float(floor_z), \
            float(velocity_window_s)

    def read(self, root: Path) -> Sequence:
        root = Path(root)
        images_file = root / ("left_images.txt" if self.camera == "cam0" else "right_images.txt")
        calibration = find_calibration(root, self.calibration)
        camera, cam_T_imu_flu, shift = kalibr_camera(calibration, self.camera)

        rows, lines = read_table(images_file, 3, what="image list", numeric=2)
        t_cam = numbers(rows, 1, 2)[:, 0]
        check_increasing(t_cam, images_file, lines, "image")
        paths = [root / row[2] for row in rows]
        names = [f"{images_file}:{line}" for line in lines]
        check_files_exist(paths, names)
        load = image_loader(paths, names)
        check_resolution(load, camera, calibration)
        load = with_resolution_check(load, camera, calibration, names)

        imu_file = root / "imu.txt"
        gt_file = root / "groundtruth.txt"

        return Sequence(
            name=root.name, source=root, format="uzh_fpv",
            frames=Frames(t_cam + shift, load, names), camera=camera,
            cam_T_imu=cam_T_imu_flu @ FRD_TO_FLU, timeshift_cam_imu=shift, imu_frame="frd",
            floor_z=-self.floor_z,  # z up -> z down
            load_imu=lambda: self.read_imu(imu_file),
            load_ground_truth=(lambda: self.read_ground_truth(gt_file)) if gt_file.is_file() else None,
        )

    def read_imu(self, path: Path) -> ImuSamples:
        rows, lines = read_table(path, 8, what="IMU table")
        values = numbers(rows, 1, 8)
        t = values[:, 0]
        check_increasing(t, path, lines, "IMU")
        check_gaps(t, path, lines, self.max_imu_gap_s, "sequence_settings.max_imu_gap_s")
        frd_R_flu = FLU_R_FRD.T
        return ImuSamples(t, values[:, 1:4] @ frd_R_flu.T, values[:, 4:7] @ frd_R_flu.T)

    def read_ground_truth(self, path: Path) -> GroundTruth:
        rows, lines = read_table(path, 9, what="ground truth")
        values = numbers(rows, 1, 9)
        t = values[:, 0]
        check_increasing(t, path, lines, "ground-truth")
        check_quaternions(values[:, 4:8], path, lines, "ground truth")
        world_R_imu_zup = quaternion_to_rotation(quaternion_xyzw_to_wxyz(values[:, 4:8]))
        position, world_R_imu = pose_zup_to_ned(values[:, 1:4], world_R_imu_zup, FLU_R_FRD)
        return GroundTruth(t, position, world_R_imu, velocity_from_positions(t, position, self.velocity_window_s))
