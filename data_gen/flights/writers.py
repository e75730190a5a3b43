"""Writing a simulated flight as a EuRoC / ASL folder or a UZH-FPV folder.

Both are the exact inverses of the readers in :mod:`posenet_lab.sequences.readers` (their conversions run
backwards with the same constants of :mod:`posenet_lab.geometry.frames`): the simulation's world is z down, its
body (and IMU) front-right-down; numbers are written with ``repr`` (shortest round trip), so a reader recovers
them exactly. Frames are written one at a time (:meth:`write_frame`), never held together.

EuRoC (``mav0/``): ``cam0/data.csv`` + ``cam0/data/<ns>.png`` + ``cam0/sensor.yaml`` (``T_BS`` = body_T_cam,
pinhole intrinsics, radial-tangential zeros); ``imu0/data.csv`` (body FRD axes) + ``sensor.yaml`` (``T_BS``
identity, Kalibr noise values); ``state_groundtruth_estimate0/data.csv`` (17 columns: the body pose in a z-up
world, ``NED_R_ZUP`` applied to positions, velocities and the world side of the rotation; ``q_RS`` w-first; the
true biases); ``range0/data.csv`` (ns, distance m) + ``sensor.yaml``.

UZH-FPV: ``left_images.txt`` + ``img/image_0_N.png`` (camera times ``t_imu - timeshift_cam_imu``), ``imu.txt``
(front-left-up axes: ``FLU_R_FRD`` applied), ``groundtruth.txt`` (z-up world, FLU body, ``qx qy qz qw``),
``camchain-imucam-sim.yaml`` (Kalibr: ``T_cam_imu`` from the FLU IMU, equidistant model, ``timeshift_cam_imu``)
and ``range.txt`` (``id t distance``; not part of the published layout, ignored by the reader).
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from posenet_lab.geometry.frames import FLU_R_FRD, FRD_R_FLU, NED_R_ZUP, rotation_to_quaternion


def num(x) -> str:
    """A float as its shortest round-trip text."""
    return repr(float(x) + 0.0)  # + 0.0: no "-0.0"


def yaml_num(x) -> str:
    """A float that YAML 1.1 (PyYAML) reads back as a float: its mantissa always has a dot (``1.0e-05``)."""
    text = num(x)
    if "e" in text:
        mantissa, exponent = text.split("e")
        if "." not in mantissa:
            mantissa += ".0"
        text = f"{mantissa}e{exponent if exponent[0] in '+-' else '+' + exponent}"
    return text


def yaml_list(values) -> str:
    return "[" + ", ".join(yaml_num(v) for v in np.ravel(values)) + "]"


def zup_pose(position_ned: np.ndarray, world_R_body_ned: np.ndarray, project_R_body=None):
    """Inverse of :func:`posenet_lab.geometry.frames.pose_zup_to_ned`: the project's z-down pose -> z-up world
    (``project_R_body``: from the dataset's body frame to the project's, e.g. ``FRD_R_FLU``)."""
    position = np.asarray(position_ned) @ NED_R_ZUP  # row form of NED_R_ZUPᵀ @ p (NED_R_ZUP is its own inverse)
    rotation = NED_R_ZUP.T @ np.asarray(world_R_body_ned)
    if project_R_body is not None:
        rotation = rotation @ project_R_body
    return position, rotation


def _png(path: Path, image: np.ndarray) -> None:
    if not cv2.imwrite(str(path), image):
        raise OSError(f"could not write {path}")


class EurocWriter:
    def __init__(self, root: Path) -> None:
        self.root = Path(root)
        self.mav = self.root / "mav0"
        for sub in ("cam0/data", "imu0", "state_groundtruth_estimate0", "range0"):
            (self.mav / sub).mkdir(parents=True, exist_ok=True)
        self._frames = None

    def write_calibration(self, camera, cam_T_imu: np.ndarray, fps: float, imu_cfg, imu_rate: float,
                          range_cfg) -> None:
        body_T_cam = np.linalg.inv(cam_T_imu)  # the body is the IMU
        (self.mav / "cam0" / "sensor.yaml").write_text(
            "# Simulated camera (data_gen.simulate): pinhole, no distortion; T_BS maps camera points to the body\n"
            "sensor_type: camera\ncomment: simulated downward/tilted camera (data_gen.simulate)\n"
            f"T_BS:\n  cols: 4\n  rows: 4\n  data: {yaml_list(body_T_cam)}\n"
            f"rate_hz: {yaml_num(fps)}\nresolution: [{camera.width}, {camera.height}]\ncamera_model: pinhole\n"
            f"intrinsics: {yaml_list([camera.fx, camera.fy, camera.cx, camera.cy])}\n"
            "distortion_model: radial-tangential\ndistortion_coefficients: [0.0, 0.0, 0.0, 0.0]\n")
        (self.mav / "imu0" / "sensor.yaml").write_text(
            "# Simulated IMU (data_gen.simulate): body axes front-right-down; Kalibr noise model\n"
            "sensor_type: imu\ncomment: simulated IMU (data_gen.simulate)\n"
            f"T_BS:\n  cols: 4\n  rows: 4\n  data: {yaml_list(np.eye(4))}\nrate_hz: {yaml_num(imu_rate)}\n"
            f"gyroscope_noise_density: {yaml_num(imu_cfg.gyro_noise_density)}\n"
            f"gyroscope_random_walk: {yaml_num(imu_cfg.gyro_random_walk)}\n"
            f"accelerometer_noise_density: {yaml_num(imu_cfg.accel_noise_density)}\n"
            f"accelerometer_random_walk: {yaml_num(imu_cfg.accel_random_walk)}\n")
        (self.mav / "range0" / "sensor.yaml").write_text(
            "# Simulated range finder (data_gen.simulate): distance along the body's down axis from the body origin\n"
            "sensor_type: range\ncomment: simulated range finder (data_gen.simulate)\n"
            f"T_BS:\n  cols: 4\n  rows: 4\n  data: {yaml_list(np.eye(4))}\nrate_hz: {yaml_num(range_cfg.rate_hz)}\n"
            f"noise_std_m: {yaml_num(range_cfg.noise_m)}\n")

    def write_imu(self, ns: np.ndarray, gyro: np.ndarray, accel: np.ndarray) -> None:
        with open(self.mav / "imu0" / "data.csv", "w") as f:
            f.write("#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
                    "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n")
            for t, w, a in zip(ns, gyro, accel):
                f.write(f"{int(t)}," + ",".join(map(num, (*w, *a))) + "\n")

    def write_ground_truth(self, ns, position, world_R_body, velocity, gyro_bias, accel_bias) -> None:
        p_zup, R_zup = zup_pose(position, world_R_body)
        q = rotation_to_quaternion(R_zup)  # w first
        v_zup = np.asarray(velocity) @ NED_R_ZUP
        with open(self.mav / "state_groundtruth_estimate0" / "data.csv", "w") as f:
            f.write("#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], "
                    "q_RS_z [], v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], "
                    "b_w_RS_S_y [rad s^-1], b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], "
                    "b_a_RS_S_z [m s^-2]\n")
            for row in zip(ns, p_zup, q, v_zup, gyro_bias, accel_bias):
                f.write(f"{int(row[0])}," + ",".join(map(num, np.concatenate(row[1:]))) + "\n")

    def write_range(self, ns: np.ndarray, distance: np.ndarray) -> None:
        with open(self.mav / "range0" / "data.csv", "w") as f:
            f.write("#timestamp [ns],distance [m]\n")
            for t, d in zip(ns, distance):
                f.write(f"{int(t)},{num(d)}\n")

    def open_frames(self) -> None:
        self._frames = open(self.mav / "cam0" / "data.csv", "w")
        self._frames.write("#timestamp [ns],filename\n")

    def write_frame(self, index: int, ns: int, image: np.ndarray) -> None:
        name = f"{int(ns)}.png"
        _png(self.mav / "cam0" / "data" / name, image)
        self._frames.write(f"{int(ns)},{name}\n")

    def close(self) -> None:
        if self._frames is not None:
            self._frames.close()
            self._frames = None


class UzhFpvWriter:
    CAMCHAIN = "camchain-imucam-sim.yaml"

    def __init__(self, root: Path, timeshift_cam_imu: float) -> None:
        self.root = Path(root)
        (self.root / "img").mkdir(parents=True, exist_ok=True)
        self.shift = float(timeshift_cam_imu)
        self._frames = None

    def write_calibration(self, camera, cam_T_imu: np.ndarray, **_) -> None:
        frd_T_flu = np.eye(4)
        frd_T_flu[:3, :3] = FRD_R_FLU
        cam_T_imu_flu = cam_T_imu @ frd_T_flu  # inverse of the reader's cam_T_imu_flu @ FRD_TO_FLU
        rows = "\n".join(f"  - {yaml_list(row)}" for row in cam_T_imu_flu)
        (self.root / self.CAMCHAIN).write_text(
            "# Simulated UZH-FPV-like camera (data_gen.simulate): the published indoor-45 cam0 intrinsics; T_cam_imu\n"
            "# maps points of the (front-left-up) IMU frame into the camera frame; t_imu = t_cam + timeshift_cam_imu\n"
            f"cam0:\n  T_cam_imu:\n{rows}\n  cam_overlaps: []\n  camera_model: pinhole\n"
            f"  distortion_coeffs: {yaml_list(camera.coefficients)}\n  distortion_model: equidistant\n"
            f"  intrinsics: {yaml_list([camera.fx, camera.fy, camera.cx, camera.cy])}\n"
            f"  resolution: [{camera.width}, {camera.height}]\n  rostopic: /snappy_cam/stereo_l\n"
            f"  timeshift_cam_imu: {yaml_num(self.shift)}\n")

    def write_imu(self, ns: np.ndarray, gyro: np.ndarray, accel: np.ndarray) -> None:
        gyro_flu, accel_flu = np.asarray(gyro) @ FLU_R_FRD.T, np.asarray(accel) @ FLU_R_FRD.T
        with open(self.root / "imu.txt", "w") as f:
            # The published files' header names 7 columns; their rows have 8 (an id first): kept as published.
            f.write("# timestamp ang_vel_x ang_vel_y ang_vel_z lin_acc_x lin_acc_y lin_acc_z\n")
            for i, (t, w, a) in enumerate(zip(ns, gyro_flu, accel_flu)):
                f.write(f"{i} {num(int(t) * 1e-9)} " + " ".join(map(num, (*w, *a))) + "\n")

    def write_ground_truth(self, ns, position, world_R_body, velocity=None, gyro_bias=None, accel_bias=None) -> None:
        p_zup, R_zup_flu = zup_pose(position, world_R_body, FRD_R_FLU)
        q = rotation_to_quaternion(R_zup_flu)  # w first -> written x y z w
        with open(self.root / "groundtruth.txt", "w") as f:
            f.write("# id timestamp tx ty tz qx qy qz qw\n")
            for i, (t, p, qi) in enumerate(zip(ns, p_zup, q)):
                f.write(f"{i} {num(int(t) * 1e-9)} " + " ".join(map(num, (*p, *qi[1:], qi[0]))) + "\n")

    def write_range(self, ns: np.ndarray, distance: np.ndarray) -> None:
        with open(self.root / "range.txt", "w") as f:
            f.write("# id timestamp distance\n")
            for i, (t, d) in enumerate(zip(ns, distance)):
                f.write(f"{i} {num(int(t) * 1e-9)} {num(d)}\n")

    def open_frames(self) -> None:
        self._frames = open(self.root / "left_images.txt", "w")
        self._frames.write("# id timestamp image_name\n")

    def write_frame(self, index: int, ns: int, image: np.ndarray) -> None:
        name = f"img/image_0_{index}.png"
        _png(self.root / name, image)
        self._frames.write(f"{index} {num(int(ns) * 1e-9 - self.shift)} {name}\n")

    def close(self) -> None:
        if self._frames is not None:
            self._frames.close()
            self._frames = None
