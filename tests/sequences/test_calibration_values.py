"""A camera calibration with a value that is not a finite number (``.nan`` in a sensor.yaml) is refused at the reader,
naming the file and the value, before any frame is resampled (it used to give all-zero frames and exit 0); so are
calibrations of an impossible camera, frames of another size, zero quaternions and float-written nanoseconds."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from data_gen import simulate
from posenet_lab.configs import compose
from posenet_lab.sequences import SequenceError, open_sequence
from posenet_lab.sequences.sequence import CameraModel
from posenet_lab.sequences.textio import natural_key

TINY = ["flight=hover", "format=euroc", "camera=down", "duration_s=0.5", "camera_timing.fps=10",
        "render.renders_per_exposure=2", "progress=false", "floor.tile_px=128"]


def test_a_nan_in_the_intrinsics_is_named_with_its_file_by_fly(tmp_path):
    flight = tmp_path / "flight"
    simulate.fly(compose("fly", [f"out={flight}", *TINY]))
    sensor = flight / "mav0" / "cam0" / "sensor.yaml"
    text = sensor.read_text()
    assert "intrinsics: [159.5, 159.5, 159.5, 111.5]" in text
    sensor.write_text(text.replace("[159.5, 159.5, 159.5, 111.5]", "[159.5, 159.5, .nan, 111.5]"))
    with pytest.raises(SequenceError, match=r"sensor\.yaml.*cx=nan is not a finite number"):
        open_sequence(flight)
    result = subprocess.run([sys.executable, "-m", "posenet_lab.fly", f"sequence={flight}", "baselines=[sift]",
                             "plots=false", f"out={tmp_path / 'fly'}", f"hydra.run.dir={tmp_path / 'hydra'}"],
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 1
    last = result.stderr.strip().splitlines()[-1]
    assert last.startswith("error: ") and str(sensor) in last and "cx=nan" in last
    assert not (tmp_path / "fly" / "metrics.json").exists()


@pytest.mark.parametrize("field,value", [("fx", float("inf")), ("cy", float("nan"))])
def test_the_camera_model_refuses_values_that_are_not_finite(field, value):
    values = {"width": 320, "height": 224, "fx": 159.5, "fy": 159.5, "cx": 159.5, "cy": 111.5, field: value}
    with pytest.raises(SequenceError, match=f"{field}={value} is not a finite number"):
        CameraModel(**values)
    with pytest.raises(SequenceError, match="distortion coefficient 2=nan"):
        CameraModel(320, 224, 159.5, 159.5, 159.5, 111.5, "radtan", (0.1, 0.0, float("nan"), 0.0))


@pytest.mark.parametrize("table,column", [("imu0", 2), ("state_groundtruth_estimate0", 1)])
def test_a_nan_or_inf_in_an_imu_or_ground_truth_row_is_named_by_file_and_line(tmp_path, table, column):
    """A NaN in an IMU row used to end in "SVD did not converge", one in a ground-truth row in NaN tokens in
    metrics.json; both are refused at the reader, naming the file and the line."""
    flight = tmp_path / "flight"
    simulate.fly(compose("fly", [f"out={flight}", *TINY]))
    data = flight / "mav0" / table / "data.csv"
    lines = data.read_text().splitlines()
    fields = lines[3].split(",")
    fields[column] = "nan" if table == "imu0" else "inf"
    lines[3] = ",".join(fields)
    data.write_text("\n".join(lines) + "\n")
    with pytest.raises(SequenceError, match=rf"{data}:4: '(nan|inf)' is not a finite number"):
        sequence = open_sequence(flight)
        sequence.imu, sequence.ground_truth  # noqa: B018 (read lazily)


def test_a_frame_step_of_zero_is_refused_naming_the_setting(tmp_path):
    flight = tmp_path / "flight"
    simulate.fly(compose("fly", [f"out={flight}", *TINY]))
    result = subprocess.run([sys.executable, "-m", "posenet_lab.fly", f"sequence={flight}", "frames.step=0",
                             "plots=false", f"out={tmp_path / 'fly'}", f"hydra.run.dir={tmp_path / 'hydra'}"],
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 1
    assert result.stderr.strip().splitlines()[-1] == "error: frames.step=0 must be a whole number >= 1"


# ---------------------------------------------------------------------------------------------------------------
# Bad calibrations, frames and table rows of both folder formats: each named by its file (and line, or frame)


@pytest.fixture(scope="module")
def flights(tmp_path_factory):
    """A tiny simulated flight of each folder format (EuRoC: pinhole; UZH-FPV: fisheye camchain), made once."""
    root = tmp_path_factory.mktemp("flights")
    for fmt in ("euroc", "uzh_fpv"):
        simulate.fly(compose("fly", [f"out={root / fmt}", *[o for o in TINY if o != "format=euroc"], f"format={fmt}"]))
    return root


def copy_of(flights, fmt: str, tmp_path):
    return Path(shutil.copytree(flights / fmt, tmp_path / fmt))


def calibration_file(flight, fmt: str):
    return flight / "mav0" / "cam0" / "sensor.yaml" if fmt == "euroc" else flight / "camchain-imucam-sim.yaml"


def edit_calibration(flight, fmt: str, **changes):
    """Set keys of the camera's calibration entry (EuRoC's sensor.yaml, the camchain's cam0); returns the file."""
    path = calibration_file(flight, fmt)
    data = yaml.safe_load(path.read_text())
    (data if fmt == "euroc" else data["cam0"]).update(changes)
    path.write_text(yaml.safe_dump(data))
    return path


def edit_row(path, index: int, column: int, value: str, delimiter: str) -> int:
    """Set one field of line ``index`` (0-based) of a text table; returns its line number."""
    lines = path.read_text().splitlines()
    fields = lines[index].split(delimiter)
    fields[column] = value
    lines[index] = delimiter.join(fields)
    path.write_text("\n".join(lines) + "\n")
    return index + 1


@pytest.mark.parametrize("fmt", ["euroc", "uzh_fpv"])
@pytest.mark.parametrize("change,message", [
    ("negative fx", r"camera \d+x\d+ with fx=-\d.* is not valid \(.*positive focal lengths\)"),
    ("radtan with 3 coefficients", "a radtan camera needs 4 or 5 distortion coefficients, got 3"),
    ("3 intrinsics", r"intrinsics must be a list of 4 numbers \[fu, fv, pu, pv\], got \[\d"),
])
def test_a_bad_camera_calibration_is_named_with_its_file(flights, tmp_path, fmt, change, message):
    flight = copy_of(flights, fmt, tmp_path)
    entry = yaml.safe_load(calibration_file(flight, fmt).read_text())
    intrinsics = (entry if fmt == "euroc" else entry["cam0"])["intrinsics"]
    coefficients = "distortion_coefficients" if fmt == "euroc" else "distortion_coeffs"
    changes = {"negative fx": {"intrinsics": [-intrinsics[0], *intrinsics[1:]]},
               "radtan with 3 coefficients": {"distortion_model": "radtan", coefficients: [0.01, 0.0, 0.0]},
               "3 intrinsics": {"intrinsics": intrinsics[1:]}}[change]
    path = edit_calibration(flight, fmt, **changes)
    with pytest.raises(SequenceError, match=message) as caught:
        open_sequence(flight)
    assert str(caught.value).startswith(str(path))


@pytest.mark.parametrize("fmt", ["euroc", "uzh_fpv"])
def test_a_frame_of_another_size_than_the_calibration_is_named_with_the_frame_and_the_calibration(
        flights, tmp_path, fmt):
    """The first frame is checked when the sequence is opened; a later one when it is read (it used to reach the
    resampler, whose message named neither the frame nor the file)."""
    flight = copy_of(flights, fmt, tmp_path)
    images = sorted((flight / ("mav0/cam0/data" if fmt == "euroc" else "img")).glob("*.png"),
                    key=lambda p: natural_key(p.name))
    cv2.imwrite(str(images[2]), np.zeros((100, 120), np.uint8))
    sequence = open_sequence(flight)
    sequence.frames[1]  # noqa: B018 (the right size)
    listing = flight / ("mav0/cam0/data.csv" if fmt == "euroc" else "left_images.txt")
    size = f"{sequence.camera.width}x{sequence.camera.height}"
    with pytest.raises(SequenceError) as caught:
        sequence.frames[2]  # noqa: B018
    assert str(caught.value) == (f"{listing}:4: the image is 120x100, not the resolution {size} of the calibration "
                                 f"{calibration_file(flight, fmt)}")


def test_a_frame_of_another_size_is_one_line_from_fly(flights, tmp_path):
    flight = copy_of(flights, "euroc", tmp_path)
    cv2.imwrite(str(sorted((flight / "mav0/cam0/data").glob("*.png"))[2]), np.zeros((100, 120), np.uint8))
    result = subprocess.run([sys.executable, "-m", "posenet_lab.fly", f"sequence={flight}", "baselines=[sift]",
                             "plots=false", f"out={tmp_path / 'fly'}", f"hydra.run.dir={tmp_path / 'hydra'}"],
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 1 and "Traceback" not in result.stderr, result.stderr[-2000:]
    assert result.stderr.strip().splitlines()[-1] == (
        f"error: {flight / 'mav0/cam0/data.csv'}:4: the image is 120x100, not the resolution 320x224 of the "
        f"calibration {flight / 'mav0/cam0/sensor.yaml'}")


@pytest.mark.parametrize("fmt", ["euroc", "uzh_fpv"])
def test_a_zero_quaternion_in_the_ground_truth_is_named_by_file_and_line(flights, tmp_path, fmt):
    flight = copy_of(flights, fmt, tmp_path)
    if fmt == "euroc":
        table, columns, delimiter = flight / "mav0/state_groundtruth_estimate0/data.csv", range(4, 8), ","
    else:
        table, columns, delimiter = flight / "groundtruth.txt", range(5, 9), " "
    for column in columns:
        line = edit_row(table, 4, column, "0.0", delimiter)
    with pytest.raises(SequenceError, match=re.escape(f"{table}:{line}: the orientation quaternion [0.0, 0.0, 0.0, "
                                                      "0.0] has zero length (ground truth)")):
        open_sequence(flight).ground_truth  # noqa: B018 (read lazily)


@pytest.mark.parametrize("table", ["cam0", "imu0", "state_groundtruth_estimate0", "range0"])
@pytest.mark.parametrize("value", ["1.0011e11", "100015000000.5"])
def test_a_nanosecond_timestamp_written_as_a_float_is_refused_by_file_and_line(flights, tmp_path, table, value):
    """EuRoC's timestamps are integer nanoseconds; one written as a float (which holds whole nanoseconds of
    today's clock no longer) is refused, naming the file and the line, instead of an int() traceback."""
    flight = copy_of(flights, "euroc", tmp_path)
    data = flight / "mav0" / table / "data.csv"
    line = edit_row(data, 3, 0, value, ",")
    with pytest.raises(SequenceError, match=re.escape(f"{data}:{line}: ") + r"[\w-]+ timestamp "
                       + re.escape(f"'{value}' is not written as an integer")):
        sequence = open_sequence(flight)
        sequence.imu, sequence.ground_truth, sequence.range_finder  # noqa: B018 (read lazily)
