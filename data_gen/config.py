"""Checks of a generation config, run before any work, with messages that name the setting."""

from __future__ import annotations

import signal

import numpy as np
from omegaconf import DictConfig, OmegaConf

from posenet_lab.configs import ConfigError, is_whole
from posenet_lab.data.store import config_digest
from posenet_lab.geometry import Intrinsics

from .sensor import SensorError, SensorSpec

SPLITS = ("train", "val", "test")
SPLIT_STREAM = {name: k for k, name in enumerate(SPLITS)}
# Settings of a run that do not change the bytes it writes (left out of the data set's identity, so that a run
# started again with other values of these resumes the same data set).
RUN_SETTINGS = ("workers", "out", "overwrite", "progress", "device", "kill_after_chunks")


def _range(cfg: DictConfig, key: str, name: str, low_min: float | None = None) -> tuple[float, float]:
    value = OmegaConf.select(cfg, key)
    if value is None or len(value) != 2:
        raise ConfigError(f"{name} must be a [low, high] pair, got {value}")
    low, high = float(value[0]), float(value[1])
    if low > high:
        raise ConfigError(f"{name}={[low, high]} is inverted: low must not exceed high")
    if low_min is not None and low < low_min:
        raise ConfigError(f"{name}={[low, high]}: values must be at least {low_min}")
    return low, high


def intrinsics_of(preset: DictConfig) -> Intrinsics:
    try:
        return Intrinsics(width=int(preset.image.width), height=int(preset.image.height), **preset.intrinsics)
    except (TypeError, ValueError) as err:
        raise ConfigError(f"data_gen.intrinsics / data_gen.image: {err}") from err


def validate_preset(preset: DictConfig) -> None:
    """Check a ``data_gen`` preset; raises :class:`ConfigError` naming the first bad setting."""
    p = "data_gen"
    intrinsics = intrinsics_of(preset)
    dt, fps = float(preset.timing.dt), float(preset.timing.fps)
    if dt <= 0:
        raise ConfigError(f"{p}.timing.dt must be positive, got {dt}")
    if fps <= 0:
        raise ConfigError(f"{p}.timing.fps must be positive, got {fps}")
    _, exp_high = _range(preset, "timing.exposure_s", f"{p}.timing.exposure_s", low_min=dt)
    if round(exp_high / dt) > round(1.0 / (fps * dt)):
        raise ConfigError(
            f"{p}.timing.exposure_s high={exp_high} s exceeds the frame interval 1/fps = {1.0 / fps:.6f} s"
        )
    for axis in ("roll", "pitch", "yaw"):
        _range(preset, f"attitude_deg.{axis}", f"{p}.attitude_deg.{axis}")
    for axis in "xyz":
        _range(preset, f"body_rates_deg.{axis}", f"{p}.body_rates_deg.{axis}")
    mode = preset.velocity.mode
    if mode == "box":
        for axis in "xyz":
            _range(preset, f"velocity.{axis}", f"{p}.velocity.{axis}")
    elif mode == "norm":
        if preset.velocity.norm is None or float(preset.velocity.norm) < 0:
            raise ConfigError(f"{p}.velocity.norm must be a non-negative number, got {preset.velocity.norm}")
    else:
        raise ConfigError(f"{p}.velocity.mode={mode!r} is unknown; use 'box' or 'norm'")
    # Even the least tilted camera of the envelope must see the plane within the allowed ray angle.
    least_tilt = [0.0 if low <= 0 <= high else min(abs(low), abs(high)) for low, high in (
        _range(preset, f"attitude_deg.{axis}", f"{p}.attitude_deg.{axis}") for axis in ("roll", "pitch"))]
    half_diag = np.degrees(np.arctan(np.hypot(intrinsics.width / 2 / intrinsics.fx,
                                              intrinsics.height / 2 / intrinsics.fy)))
    best = np.degrees(np.arccos(np.cos(np.radians(least_tilt[0])) * np.cos(np.radians(least_tilt[1])))) + half_diag
    limit = float(preset.placement.max_ray_angle_deg)
    if best >= limit:
        raise ConfigError(
            f"{p}.attitude_deg: even the least tilted camera (roll {least_tilt[0]}, pitch {least_tilt[1]} deg) sees "
            f"rays {best:.0f} deg off the nadir, beyond {p}.placement.max_ray_angle_deg={limit}"
        )
    if int(preset.placement.max_texture_px) < 16:
        raise ConfigError(f"{p}.placement.max_texture_px must be >= 16, got {preset.placement.max_texture_px}")
    if float(preset.blur.max_render_spacing_px) <= 0:
        raise ConfigError(f"{p}.blur.max_render_spacing_px must be positive, got {preset.blur.max_render_spacing_px}")
    low, _ = _range(preset, "placement.texture_px_per_image_px", f"{p}.placement.texture_px_per_image_px")
    if low <= 0:
        raise ConfigError(f"{p}.placement.texture_px_per_image_px must be positive, got {low}")
    if float(preset.placement.min_texture_px_per_image_px) <= 0:
        raise ConfigError(f"{p}.placement.min_texture_px_per_image_px must be positive")
    if float(preset.rejection.min_mean_gradient) < 0:
        raise ConfigError(f"{p}.rejection.min_mean_gradient must be >= 0, got {preset.rejection.min_mean_gradient}")
    if int(preset.rejection.max_attempts) < 1:
        raise ConfigError(f"{p}.rejection.max_attempts must be >= 1, got {preset.rejection.max_attempts}")
    for split, size in preset.split_sizes.items():
        if split not in SPLITS or int(size) < 0:
            raise ConfigError(f"{p}.split_sizes.{split}={size}: splits are {SPLITS} with sizes >= 0")


def sensor_of(cfg: DictConfig) -> SensorSpec:
    """The config's ``sensor`` checked (:class:`~data_gen.sensor.SensorSpec`); the ideal one where there is none."""
    node = OmegaConf.select(cfg, "sensor")
    try:
        return SensorSpec.from_config(OmegaConf.to_container(node, resolve=True) if node is not None
                                      else {"name": "ideal"})
    except SensorError as error:
        raise ConfigError(str(error)) from None


def without_ideal_sensor(config: dict) -> dict:
    """``config`` (a resolved mapping) without its ``sensor`` where that is the ideal one."""
    sensor = config.get("sensor")
    if sensor is not None and SensorSpec.from_config(sensor).is_ideal:
        config = {key: value for key, value in config.items() if key != "sensor"}
    return config


def validate(cfg: DictConfig) -> int:
    """Check a whole ``generate`` config; returns the number of pairs to generate."""
    validate_preset(cfg.data_gen)
    sensor_of(cfg)
    if cfg.split not in SPLITS:
        raise ConfigError(f"split={cfg.split!r} is unknown; use one of {SPLITS}")
    if cfg.num_pairs is None:
        if cfg.split not in cfg.data_gen.split_sizes:
            raise ConfigError(f"num_pairs is unset and data_gen.split_sizes has no {cfg.split!r} entry")
        num_pairs = int(cfg.data_gen.split_sizes[cfg.split])
    else:
        num_pairs = int(cfg.num_pairs)
    if num_pairs < 0:
        raise ConfigError(f"num_pairs must be >= 0, got {num_pairs}")
    if int(cfg.chunk_size) < 1:
        raise ConfigError(f"chunk_size must be >= 1, got {cfg.chunk_size}")
    if cfg.workers is not None and int(cfg.workers) < 1:
        raise ConfigError(f"workers must be >= 1 (or null for every core), got {cfg.workers}")
    if cfg.renderer not in ("cv2", "torch"):
        raise ConfigError(f"renderer={cfg.renderer!r} is unknown; use 'cv2' or 'torch'")
    if cfg.renderer == "torch":
        check_device(str(cfg.device), "device")
    kill_after_chunks(cfg)
    return num_pairs


def check_device(device: str, setting: str) -> None:
    """A torch device string that this machine can use, before anything is created on it."""
    import torch

    try:
        parsed = torch.device(device)
    except (RuntimeError, ValueError):
        raise ConfigError(f"{setting}={device!r} is not a torch device; use cpu or cuda") from None
    if parsed.type == "cuda" and not torch.cuda.is_available():
        raise ConfigError(f"{setting}={device!r}, but this torch has no usable CUDA device "
                          "(torch.cuda.is_available() is False); use device=cpu or renderer=cv2")
    if parsed.type == "cuda" and parsed.index is not None and parsed.index >= torch.cuda.device_count():
        raise ConfigError(f"{setting}={device!r}, but this machine has {torch.cuda.device_count()} CUDA device(s)")


def kill_after_chunks(cfg: DictConfig) -> int | None:
    """The debug setting ``kill_after_chunks`` (null or absent: never), checked.

    Raises:
        ConfigError: it is not null or a positive integer, or this platform has no SIGKILL.
    """
    value = cfg.get("kill_after_chunks")
    if value is None:
        return None
    if not is_whole(value):
        raise ConfigError(
            f"kill_after_chunks must be null (never kill) or a positive integer (chunks written before the run "
            f"SIGKILLs itself, to test resumption), got {value!r}"
        )
    if not hasattr(signal, "SIGKILL"):
        raise ConfigError("kill_after_chunks needs SIGKILL, which this platform does not have; leave it null")
    return value


def identity(cfg: DictConfig, num_pairs: int) -> tuple[dict, str]:
    """The settings that determine a data set's bytes, and their hash (the ideal sensor's left out: its data sets
    are those made before the sensor model existed, byte for byte)."""
    resolved = without_ideal_sensor(OmegaConf.to_container(cfg, resolve=True))
    for key in RUN_SETTINGS:
        resolved.pop(key, None)
    resolved.pop("hydra", None)
    resolved["num_pairs"] = num_pairs
    return resolved, config_digest(resolved)
