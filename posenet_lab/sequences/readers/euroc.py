"""EuRoC / ASL folders (``mav0/cam0``, ``mav0/imu0``, ``mav0/state_groundtruth_estimate0``, optionally
``mav0/range0`` for a downward range finder), the layout most VIO datasets use.

Conversions, once, here: nanoseconds -> seconds; the z-up world -> z down; ``T_BS`` (sensor -> body) of the
camera and the IMU -> ``cam_T_imu``; the ground truth (the body's pose, w-first quaternion, velocity) -> the IMU's.
The IMU's axes are kept as the sensor's (``imu_frame="sensor"``). Camera and IMU share a clock (hardware
synchronised); ``timeshift_cam_imu`` is a setting for rigs that are not.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from posenet_lab.geometry.frames import NED_R_ZUP, pose_zup_to_ned, quaternion_to_rotation

from ..sequence import Frames, GroundTruth, ImuSamples, RangeSamples, Sequence, SequenceError
from ..textio import check_gaps, check_increasing, check_quaternions, nanoseconds, numbers, read_table
from . import SEQUENCE_FORMATS
from .calibration import camera_model, euroc_sensor
from .common import check_files_exist, check_resolution, image_loader, with_resolution_check


def mav_folder(root: Path) -> Path:
    return root / "mav0" if (root / "mav0").is_dir() else root


@SEQUENCE_FORMATS.register("euroc")
class EurocReader:
    """Settings: ``camera`` (``cam0``), ``imu`` (``imu0``), ``ground_truth`` (``state_groundtruth_estimate0``),
    ``max_imu_gap_s``, ``floor_z`` (the floor's height in the dataset's z-up world), ``timeshift_cam_imu``."""

    @staticmethod
    def detect(root: Path) -> bool:
        mav = mav_folder(Path(root))
        return (mav / "cam0" / "data.csv").is_file() and (mav / "imu0" / "data.csv").is_file()

    def __init__(self, camera: str = "cam0", imu: str = "imu0", ground_truth: str = "state_groundtruth_estimate0",
                 max_imu_gap_s: float = 0.05, floor_z: float = 0.0, timeshift_cam_imu: float = 0.0) -> None:
        self.camera, self.imu, self.ground_truth = camera, imu, ground_truth
        self.max_imu_gap_s, self.floor_z, self.shift = float(max_imu_gap_s), float(floor_z), float(timeshift_cam_imu)

    def read(self, root: Path) -> Sequence:
        root = Path(root)
        mav = mav_folder(root)
        cam_dir, imu_dir = mav / self.camera, mav / self.imu
        cam_sensor_file = cam_dir / "sensor.yaml"
        cam_sensor, body_T_cam = euroc_sensor(cam_sensor_file)
        _, body_T_imu = euroc_sensor(imu_dir / "sensor.yaml")
        camera = camera_model(cam_sensor, str(cam_sensor_file))

        list_file = cam_dir / "data.csv"
        rows, lines = read_table(list_file, 2, delimiter=",", what="image list", numeric=1)
        t_cam = nanoseconds(rows, lines, list_file, "image")
        check_increasing(t_cam, list_file, lines, "image")
        paths = [cam_dir / "data" / row[1] for row in rows]
        names = [f"{list_file}:{line}" for line in lines]
        check_files_exist(paths, names)
        load = image_loader(paths, names)
        check_resolution(load, camera, cam_sensor_file)
        load = with_resolution_check(load, camera, cam_sensor_file, names)

        gt_file = mav / self.ground_truth / "data.csv"
        range_file = mav / "range0" / "data.csv"
        return Sequence(
            name=root.name, source=root, format="euroc",
            frames=Frames(t_cam * 1e-9 + self.shift, load, names), camera=camera,
            cam_T_imu=np.linalg.inv(body_T_cam) @ body_T_imu, timeshift_cam_imu=self.shift, imu_frame="sensor",
            floor_z=-self.floor_z,
            load_imu=lambda: self.read_imu(imu_dir / "data.csv"),
            load_ground_truth=(lambda: self.read_ground_truth(gt_file, body_T_imu)) if gt_file.is_file() else None,
            load_range=(lambda: self.read_range(range_file)) if range_file.is_file() else None,
        )

    def read_range(self, path: Path) -> RangeSamples:
        """``range0/data.csv``: ns, distance (m) along the range finder's axis (not in EuRoC itself; rigs with a
        downward range finder, and data_gen.simulate, write it)."""
        rows, lines = read_table(path, 2, delimiter=",", what="range table")
        t = nanoseconds(rows, lines, path, "range") * 1e-9
        check_increasing(t, path, lines, "range")
        return RangeSamples(t, numbers(rows, 1, 2)[:, 0])

    def read_imu(self, path: Path) -> ImuSamples:
        rows, lines = read_table(path, 7, delimiter=",", what="IMU table")
        t = nanoseconds(rows, lines, path, "IMU") * 1e-9
        check_increasing(t, path, lines, "IMU")
        check_gaps(t, path, lines, self.max_imu_gap_s, "sequence_settings.max_imu_gap_s")
        values = numbers(rows, 1, 7)
        return ImuSamples(t, values[:, 0:3], values[:, 3:6])

    def read_ground_truth(self, path: Path, body_T_imu: np.ndarray) -> GroundTruth:
        rows, lines = read_table(path, 17, delimiter=",", what="ground truth")
        t = nanoseconds(rows, lines, path, "ground-truth") * 1e-9
        check_increasing(t, path, lines, "ground-truth")
        values = numbers(rows, 1, 17)
        body_p_imu = body_T_imu[:3, 3]
        if not np.allclose(body_p_imu, 0, atol=1e-6):
            raise SequenceError(f"{path}: the IMU sits {body_p_imu.tolist()} m from the body frame of the ground "
                                "truth; its velocity would need the body's rate (not supported)")
        check_quaternions(values[:, 3:7], path, lines, "ground truth")
        world_R_body = quaternion_to_rotation(values[:, 3:7])  # q_RS, w first: body -> z-up world
        position, world_R_imu = pose_zup_to_ned(values[:, 0:3], world_R_body, body_T_imu[:3, :3])
        velocity = values[:, 7:10] @ NED_R_ZUP.T
        return GroundTruth(t, position, world_R_imu, velocity)
