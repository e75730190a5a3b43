"""Camera calibrations: Kalibr camchains (UZH-FPV and most VIO rigs) and EuRoC ``sensor.yaml`` files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from ..sequence import CameraModel, SequenceError
from .common import rigid

# Kalibr / EuRoC names of the distortion models -> the project's.
DISTORTION_NAMES = {"equidistant": "equidistant", "radtan": "radtan", "radial-tangential": "radtan",
                    "none": "none", "pinhole": "none"}


def load_yaml(path: Path, what: str) -> dict:
    path = Path(path)
    if not path.is_file():
        raise SequenceError(f"{what} {str(path)!r} does not exist")
    text = path.read_text(errors="replace")
    if text.startswith("%YAML"):  # OpenCV-style header, not YAML 1.1 that PyYAML reads
        text = text.split("\n", 1)[1]
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise SequenceError(f"{path}: not readable YAML ({error})") from None
    if not isinstance(data, dict):
        raise SequenceError(f"{path}: expected a mapping at the top level ({what})")
    return data


def _values(entry: dict, key: str, names: str, where: str) -> list:
    """``entry[key]`` as a list of as many values as ``names`` lists (e.g. ``"fu, fv, pu, pv"``); any other count is
    refused naming the file, the key and what it holds."""
    values = entry[key]
    count = len(names.split(","))
    if not isinstance(values, (list, tuple)) or len(values) != count:
        raise SequenceError(f"{where}: {key} must be a list of {count} numbers [{names}], got {values!r}")
    return [float(v) for v in values]


def camera_model(entry: dict, where: str) -> CameraModel:
    """A :class:`CameraModel` from Kalibr's (``intrinsics``, ``distortion_model``, ``distortion_coeffs``,
    ``resolution``) or EuRoC's (``distortion_coefficients``) keys."""
    try:
        model = str(entry.get("camera_model", "pinhole"))
        if model != "pinhole":
            raise SequenceError(f"{where}: camera_model {model!r} is not supported (pinhole with radtan or "
                                "equidistant distortion)")
        fu, fv, pu, pv = _values(entry, "intrinsics", "fu, fv, pu, pv", where)
        width, height = (int(v) for v in _values(entry, "resolution", "width, height", where))
        name = str(entry.get("distortion_model", "none"))
        if name not in DISTORTION_NAMES:
            raise SequenceError(f"{where}: distortion_model {name!r} is unknown; expected one of "
                                f"{sorted(DISTORTION_NAMES)}")
        coefficients = entry.get("distortion_coeffs", entry.get("distortion_coefficients", []))
        return CameraModel(width, height, fu, fv, pu, pv, DISTORTION_NAMES[name],
                           tuple(float(c) for c in coefficients))
    except KeyError as error:
        raise SequenceError(f"{where}: missing {error.args[0]!r}") from None
    except (TypeError, ValueError) as error:  # a SequenceError of the camera model too: named with its file
        if isinstance(error, SequenceError) and str(error).startswith(where):
            raise
        raise SequenceError(f"{where}: {error}") from None


def kalibr_camera(path: Path, camera: str = "cam0") -> tuple[CameraModel, np.ndarray, float]:
    """``camera``'s model, ``T_cam_imu`` (4 x 4) and ``timeshift_cam_imu`` (s) from a Kalibr camchain yaml."""
    data = load_yaml(path, "Kalibr camchain")
    if camera not in data:
        raise SequenceError(f"{path}: no camera {camera!r} (cameras: {sorted(data)}); set sequence.camera")
    entry = data[camera]
    where = f"{path} ({camera})"
    if "T_cam_imu" not in entry:
        raise SequenceError(f"{where}: missing 'T_cam_imu' (an imu-camera calibration, camchain-imucam-*.yaml)")
    return camera_model(entry, where), rigid(entry["T_cam_imu"], f"{where} T_cam_imu"), \
        float(entry.get("timeshift_cam_imu", 0.0))


def euroc_sensor(path: Path) -> tuple[dict, np.ndarray]:
    """A EuRoC ``sensor.yaml``: its mapping and ``T_BS`` (sensor -> body, 4 x 4)."""
    data = load_yaml(path, "EuRoC sensor.yaml")
    t_bs = data.get("T_BS")
    if t_bs is None:
        raise SequenceError(f"{path}: missing 'T_BS'")
    values = t_bs.get("data") if isinstance(t_bs, dict) else t_bs
    return data, rigid(values, f"{path} T_BS")
