"""Checks of a ``fly`` config, run before any work, with messages that name the setting (as ``data_gen.config``).

:func:`validate` returns a :class:`Plan`: the checked values, the clock (integer nanoseconds, so that files and
simulation share exact times) and the trajectory, already checked for feasibility (height, tilt, heading).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import MissingMandatoryValue

from posenet_lab.configs import is_number
from posenet_lab.geometry import Intrinsics
from posenet_lab.sequences.sequence import CameraModel, SequenceError

from ..config import ConfigError, check_device, sensor_of
from ..sensor import Sensor, sensor_rng
from .camera_rig import CAMERA_TILTS_DEG, cam_T_body
from .trajectory import AXES, TERM_KINDS, YAW_MODES, States, Trajectory

FORMATS = ("euroc", "uzh_fpv")
HEADINGS = ("preset", "random")
STREAM_HEADING = 5  # the random stream of start.heading=random (data_gen.flights.simulator numbers the others)
RENDERERS = ("cv2", "torch")


@dataclass
class Plan:
    """Everything a run needs, checked."""

    cfg: DictConfig
    out: Path
    format: str
    camera_name: str
    trajectory: Trajectory
    cam_T_imu: np.ndarray
    camera: CameraModel           # the camera the frames are rendered with (and calibrated as)
    imu_ns: np.ndarray            # (N,) int64 IMU / ground-truth times on the output clock
    frame_ns: np.ndarray          # (F,) int64 frame (mid-exposure) times
    range_ns: np.ndarray          # (R,) int64 range-finder times
    start_ns: int
    exposure_s: float
    renders: int
    states: States | None = None  # at imu_ns: the ground truth
    sensor: Sensor = Sensor()     # the camera's sensor (drawn once per flight from seed) and its gain
    sensor_gain: float = 1.0

    def relative(self, ns: np.ndarray) -> np.ndarray:
        """Seconds since the flight's start of clock times ``ns``."""
        return (np.asarray(ns, dtype=np.int64) - self.start_ns) * 1e-9

    def render_times(self, frame: int) -> np.ndarray:
        """``(renders,)`` seconds since the start at which frame ``frame``'s renders are taken: the midpoints of
        ``renders`` equal slices of its exposure, which is centred on its timestamp."""
        mid = self.relative(self.frame_ns[frame : frame + 1])[0]
        return mid - self.exposure_s / 2 + (np.arange(self.renders) + 0.5) * self.exposure_s / self.renders


def _number(cfg, key: str, positive: bool = False, non_negative: bool = False, integer: bool = False) -> float:
    try:
        value = OmegaConf.select(cfg, key, throw_on_missing=True)
    except MissingMandatoryValue:
        raise ConfigError(f"{key} must be set") from None
    if not is_number(value):
        raise ConfigError(f"{key} must be a finite number, got {value!r}")
    if integer and int(value) != value:
        raise ConfigError(f"{key} must be an integer, got {value!r}")
    if positive and not value > 0:
        raise ConfigError(f"{key} must be positive, got {value!r}")
    if non_negative and value < 0:
        raise ConfigError(f"{key} must be >= 0, got {value!r}")
    return float(value)


def _vector(cfg, key: str, size: int) -> np.ndarray:
    value = OmegaConf.select(cfg, key)
    try:
        array = np.asarray(list(value), dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigError(f"{key} must be a list of {size} numbers, got {value!r}") from None
    if array.shape != (size,) or not np.all(np.isfinite(array)):
        raise ConfigError(f"{key} must be a list of {size} finite numbers, got {value!r}")
    return array


def _choice(cfg, key: str, choices) -> str:
    value = OmegaConf.select(cfg, key)
    if value not in choices:
        raise ConfigError(f"{key}={value!r} is unknown; use one of {list(choices)}")
    return str(value)


def validate_flight(flight: DictConfig, drag_per_s: float = 0.0, hover_s: float = 0.0,
                    ramp_s: float = 0.0) -> Trajectory:
    """Check a ``flight`` preset's settings; returns its trajectory (of a vehicle with that rotor drag, starting
    with ``hover_s`` seconds still and ``ramp_s`` seconds easing in: the ``start`` settings)."""
    if flight is None:
        raise ConfigError("flight must be a preset (flight=hover|figure8|shuttle|flight1..flight4)")
    wrapped = OmegaConf.create({"flight": flight})
    _vector(wrapped, "flight.origin", 2)
    _number(wrapped, "flight.height_m", positive=True)
    _choice(wrapped, "flight.yaw", YAW_MODES)
    _number(wrapped, "flight.yaw_deg")
    if flight.get("yaw_rate_deg_s") is not None:
        _number(wrapped, "flight.yaw_rate_deg_s")
    terms = flight.get("terms") or []
    for i, term in enumerate(terms):
        key = f"flight.terms[{i}]"
        if not isinstance(term, DictConfig):
            raise ConfigError(f"{key} must be a mapping {{axis, kind, amplitude_m, period_s, ...}}, got {term!r}")
        node = OmegaConf.create({"t": term})
        if term.get("axis") not in AXES:
            raise ConfigError(f"{key}.axis={term.get('axis')!r} is unknown; use one of {list(AXES)}")
        if term.get("kind") not in TERM_KINDS:
            raise ConfigError(f"{key}.kind={term.get('kind')!r} is unknown; use one of {list(TERM_KINDS)}")
        for name, rule in (("amplitude_m", {}), ("period_s", {"positive": True})):
            try:
                _number(node, f"t.{name}", **rule)
            except ConfigError as error:
                raise ConfigError(str(error).replace("t.", f"{key}.", 1)) from None
        if term.get("phase_deg") is not None:
            try:
                _number(node, "t.phase_deg")
            except ConfigError as error:
                raise ConfigError(str(error).replace("t.", f"{key}.", 1)) from None
        if term.kind == "dash":
            try:
                _number(node, "t.sharpness", positive=True)
            except ConfigError as error:
                raise ConfigError(str(error).replace("t.", f"{key}.", 1)) from None
    return Trajectory.from_config(flight, drag_per_s, hover_s, ramp_s)


def check_feasible(states: States, cfg: DictConfig, trajectory: Trajectory) -> None:
    """A quadrotor can fly it: above the floor, within the tilt limit, with a defined heading."""
    low = float(states.height.min())
    if low < float(cfg.limits.min_height_m):
        i = int(np.argmin(states.height))
        raise ConfigError(f"flight.height_m / flight.terms: the flight comes down to {low:.3f} m above the floor at "
                          f"t = {states.t[i]:.3f} s, below limits.min_height_m={cfg.limits.min_height_m}")
    tilt = float(states.tilt_deg.max())
    if tilt > float(cfg.limits.max_tilt_deg):
        i = int(np.argmax(states.tilt_deg))
        raise ConfigError(f"flight.terms: the required thrust tilts the body {tilt:.1f} deg "
                          f"at t = {states.t[i]:.3f} s, "
                          f"beyond limits.max_tilt_deg={cfg.limits.max_tilt_deg} (accelerations too large)")
    if trajectory.yaw_mode == "velocity":
        heading_velocity = trajectory.path_velocity(states.t)  # the heading follows the path, also at the start
        speed = np.hypot(heading_velocity[:, 0], heading_velocity[:, 1])
        if speed.min() < float(cfg.limits.min_speed_for_velocity_yaw_m_s):
            i = int(np.argmin(speed))
            raise ConfigError(
                f"flight.yaw=velocity: the horizontal speed drops to {speed.min():.3f} m/s at t = {states.t[i]:.3f} s, "
                f"below limits.min_speed_for_velocity_yaw_m_s={cfg.limits.min_speed_for_velocity_yaw_m_s} (the "
                "heading is undefined there); use flight.yaw=constant")


def camera_model(cfg: DictConfig, fmt: str) -> CameraModel:
    """The rendered camera: the network's pinhole (``euroc``) or the UZH-FPV fisheye (``uzh_fpv``)."""
    if fmt == "euroc":
        for key in ("euroc.width", "euroc.height"):
            _number(cfg, key, positive=True, integer=True)
        for key in ("fx", "fy", "cx", "cy"):
            _number(cfg, f"euroc.intrinsics.{key}", positive=key in ("fx", "fy"))
        try:
            intr = Intrinsics(width=int(cfg.euroc.width), height=int(cfg.euroc.height), **cfg.euroc.intrinsics)
        except (TypeError, ValueError) as error:
            raise ConfigError(f"euroc.intrinsics / euroc.width / euroc.height: {error}") from None
        return CameraModel(intr.width, intr.height, intr.fx, intr.fy, intr.cx, intr.cy, "none", ())
    for key in ("uzh_fpv.width", "uzh_fpv.height"):
        _number(cfg, key, positive=True, integer=True)
    fu, fv, pu, pv = _vector(cfg, "uzh_fpv.intrinsics", 4)
    if not (fu > 0 and fv > 0):
        raise ConfigError(f"uzh_fpv.intrinsics={OmegaConf.to_container(cfg.uzh_fpv.intrinsics)} must start with "
                          "positive focal lengths fu, fv")
    k = _vector(cfg, "uzh_fpv.distortion_coeffs", 4)
    _number(cfg, "uzh_fpv.timeshift_cam_imu")
    try:
        return CameraModel(int(cfg.uzh_fpv.width), int(cfg.uzh_fpv.height), float(fu), float(fv), float(pu),
                           float(pv), "equidistant", tuple(float(c) for c in k))
    except SequenceError as error:
        raise ConfigError(f"uzh_fpv.intrinsics / uzh_fpv.width / uzh_fpv.height: {error}") from None


# float64 numbers held per sample while a flight is simulated: the states (t, position, velocity, acceleration,
# world_R_body, body rates, specific force: 25), the clock, and the IMU readings and biases (12) or the range (1).
NUMBERS_PER_IMU_SAMPLE, NUMBERS_PER_RANGE_SAMPLE, NUMBERS_PER_RENDER = 38, 27, 7


def memory_needed(duration_s: float, imu_rate: float, range_rate: float, fps: float, renders: int) -> int:
    """Bytes (at least) that the simulated signals of a flight of ``duration_s`` take in memory at once."""
    numbers = duration_s * (imu_rate * NUMBERS_PER_IMU_SAMPLE + range_rate * NUMBERS_PER_RANGE_SAMPLE
                            + fps * renders * NUMBERS_PER_RENDER)
    return int(8 * numbers)


def check_memory(needed: int, duration_s: float) -> None:
    """Refuse a flight whose signals would not fit in this machine's memory, before anything is allocated."""
    available = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    if needed > available:
        raise ConfigError(f"duration_s={duration_s:g} would need about {format_bytes(needed)} of memory for the "
                          f"simulated IMU, ground truth, range finder and render poses; this machine has "
                          f"{format_bytes(available)}: shorten duration_s (or lower imu.rate_hz / camera_timing.fps)")


def format_bytes(size: float) -> str:
    """A size in bytes as ``1.46 TiB``."""
    units = ("B", "KiB", "MiB", "GiB", "TiB", "PiB")
    k = 0
    while size >= 1024 and k < len(units) - 1:
        size, k = size / 1024, k + 1
    return f"{size:.3g} {units[k]}"


def clock(start_ns: int, duration_s: float, rate_hz: float) -> np.ndarray:
    """Sample times ``start + i / rate`` (integer ns) over ``[0, duration]``."""
    count = int(np.floor(duration_s * rate_hz + 1e-9)) + 1
    return start_ns + np.rint(np.arange(count) * (1e9 / rate_hz)).astype(np.int64)


def validate(cfg: DictConfig, check_out: bool = True) -> Plan:
    """Check a whole ``fly`` config (and that its trajectory is flyable); returns the run's :class:`Plan`.
    ``check_out``: also require ``out`` to be empty or absent unless ``overwrite`` is set."""
    try:
        out = OmegaConf.select(cfg, "out", throw_on_missing=True)
    except MissingMandatoryValue:
        raise ConfigError("out must be set: out=DIR (the folder the flight is written to)") from None
    if not out:
        raise ConfigError("out must be set: out=DIR (the folder the flight is written to)")
    fmt = _choice(cfg, "format", FORMATS)
    camera_name = _choice(cfg, "camera", CAMERA_TILTS_DEG)
    _number(cfg, "seed", integer=True, non_negative=True)
    duration = _number(cfg, "duration_s", positive=True)
    _number(cfg, "start_time_s", non_negative=True)
    fps = _number(cfg, "camera_timing.fps", positive=True)
    exposure = _number(cfg, "camera_timing.exposure_s", positive=True)
    if exposure > 1.0 / fps + 1e-12:
        raise ConfigError(f"camera_timing.exposure_s={exposure} exceeds the frame interval 1 / camera_timing.fps = "
                          f"{1.0 / fps:.6f} s")
    sensor = sensor_of(cfg).draw(sensor_rng([int(cfg.seed)]))
    exposure, sensor_gain = sensor.exposure_and_gain(exposure)  # sensor.exposure=auto: set by the scene's light
    if exposure > 1.0 / fps + 1e-12:
        raise ConfigError(f"sensor.max_exposure_s={sensor.max_exposure_s} lets the exposure ({exposure} s in this "
                          f"light) exceed the frame interval 1 / camera_timing.fps = {1.0 / fps:.6f} s")
    if exposure > duration:
        raise ConfigError(f"duration_s={duration} is shorter than one exposure (camera_timing.exposure_s={exposure})")
    renders = int(_number(cfg, "render.renders_per_exposure", positive=True, integer=True))
    if _choice(cfg, "render.renderer", RENDERERS) == "torch":
        check_device(str(cfg.render.device), "render.device")
    ray = _number(cfg, "render.max_ray_angle_deg", positive=True)
    if ray >= 90:
        raise ConfigError(f"render.max_ray_angle_deg={ray} must be below 90 (rays at 90 deg never meet the floor)")
    if cfg.render.background_grey is not None:
        grey = _number(cfg, "render.background_grey", non_negative=True)
        if grey > 255:
            raise ConfigError(f"render.background_grey={grey} must lie in 0..255")
    _number(cfg, "floor.px_per_m", positive=True)
    if _number(cfg, "floor.tile_px", positive=True, integer=True) < 16:
        raise ConfigError(f"floor.tile_px={cfg.floor.tile_px} must be at least 16")
    _number(cfg, "floor.margin_m", non_negative=True)
    if _number(cfg, "floor.max_px", positive=True, integer=True) < 64:
        raise ConfigError(f"floor.max_px={cfg.floor.max_px} must be at least 64")
    imu_rate = _number(cfg, "imu.rate_hz", positive=True)
    for key in ("gyro_noise_density", "gyro_random_walk", "accel_noise_density", "accel_random_walk",
                "gyro_turn_on_std", "accel_turn_on_std"):
        _number(cfg, f"imu.{key}", non_negative=True)
    _vector(cfg, "imu.gyro_bias", 3)
    _vector(cfg, "imu.accel_bias", 3)
    range_rate = _number(cfg, "range_finder.rate_hz", positive=True)
    _number(cfg, "range_finder.noise_m", non_negative=True)
    lever = _vector(cfg, "mount.lever_arm_m", 3)
    _number(cfg, "limits.min_height_m", positive=True)
    tilt = _number(cfg, "limits.max_tilt_deg", positive=True)
    if tilt >= 90:
        raise ConfigError(f"limits.max_tilt_deg={tilt} must be below 90")
    _number(cfg, "limits.min_speed_for_velocity_yaw_m_s", non_negative=True)
    camera = camera_model(cfg, fmt)
    drag = _number(cfg, "vehicle.drag_per_s", non_negative=True)
    hover = _number(cfg, "start.hover_s", non_negative=True)
    ramp = _number(cfg, "start.ramp_s", non_negative=True)
    if hover > 0 and ramp == 0:
        raise ConfigError(f"start.hover_s={hover} needs start.ramp_s > 0: a flight cannot leave a hover at full speed")
    heading = _choice(cfg, "start.heading", HEADINGS)
    trajectory = validate_flight(cfg.get("flight"), drag, hover, ramp)
    if heading == "random":  # the whole flight turned about its start, by an angle drawn from the seed
        trajectory.rotate_about_start(float(np.random.default_rng([int(cfg.seed), STREAM_HEADING]).uniform(-np.pi,
                                                                                                       np.pi)))

    out = Path(str(out))
    if out.exists() and not out.is_dir():
        raise ConfigError(f"out={str(out)!r} exists and is not a folder")
    if check_out and out.is_dir() and any(out.iterdir()) and not cfg.overwrite:
        raise ConfigError(f"out={str(out)!r} is not empty; choose another folder or set overwrite=true")

    check_memory(memory_needed(duration, imu_rate, range_rate, fps, renders), duration)
    start_ns = int(round(float(cfg.start_time_s) * 1e9))
    imu_ns = clock(start_ns, duration, imu_rate)
    count = int(np.floor((duration - exposure) * fps + 1e-9)) + 1
    frame_ns = start_ns + np.rint((exposure / 2 + np.arange(count) / fps) * 1e9).astype(np.int64)
    range_ns = clock(start_ns, duration, range_rate)
    plan = Plan(cfg, out, fmt, camera_name, trajectory, cam_T_body(camera_name, lever), camera, imu_ns, frame_ns,
                range_ns, start_ns, exposure, renders, sensor=sensor, sensor_gain=sensor_gain)
    plan.states = trajectory.states(plan.relative(imu_ns))
    check_feasible(plan.states, cfg, trajectory)
    return plan
