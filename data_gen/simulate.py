"""Simulate a flight: ``python -m data_gen.simulate flight=<preset> out=DIR [format=euroc|uzh_fpv]
[camera=down|tilted45] [seed=S] [duration_s=...]``.

A quadrotor-consistent trajectory over a large textured floor (``conf/flight/``: hover, figure8, shuttle and
flight1..flight4, the paper's four flights by their mean / max ``|v| / h``), its IMU (Kalibr-style noise), a range
finder, ground truth at the IMU rate, and frames rendered with exposure blur (data_gen's renderer for the pinhole
camera, per-pixel fisheye rays for UZH-FPV's). Written as a EuRoC or UZH-FPV folder that
:func:`posenet_lab.sequences.open_sequence` reads back, with ``provenance.yaml`` (the resolved config, seed,
package version). The same command writes the same bytes; frames are rendered and written one at a time.
See :mod:`data_gen.flights` for the models and ``conf/fly.yaml`` for every setting.
"""

from __future__ import annotations

import logging
import os
import shutil
import time
from pathlib import Path

import hydra
import numpy as np
import yaml
from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm

from posenet_lab import __version__
from posenet_lab.cli import check_writable, reports_errors
from posenet_lab.configs import ConfigError
from posenet_lab.data import store

from .config import without_ideal_sensor
from .sensor import sensor_rng
from .flights.settings import Plan
from .flights.simulator import Simulation, all_render_poses, frame_poses, make_renderer, simulate
from .flights.trajectory import speed_over_height
from .flights.writers import EurocWriter, UzhFpvWriter
from .textures import build_texture_source

log = logging.getLogger(__name__)

# Settings that do not change the bytes written (left out of the provenance, so that the same flight written twice,
# anywhere, is the same bytes).
RUN_SETTINGS = ("hydra", "out", "overwrite", "progress")


def provenance(plan: Plan, floor, stats: dict) -> dict:
    config = without_ideal_sensor(OmegaConf.to_container(plan.cfg, resolve=True))
    for key in RUN_SETTINGS:
        config.pop(key, None)
    return {
        "generator": "data_gen.simulate",
        "package_version": __version__,
        "seed": int(plan.cfg.seed),
        "config": config,
        "frames": int(len(plan.frame_ns)),
        "imu_samples": int(len(plan.imu_ns)),
        "frame_timestamps": "mid-exposure, on the IMU clock",
        "floor": {"px_per_m": float(floor.density), "box_m": [float(v) for v in floor.box],
                  "size_px": list(floor.image.shape[::-1]), "tiles": floor.tiles},
        "statistics": stats,
    }


def flight_statistics(plan: Plan) -> dict:
    s = plan.states
    ratio = speed_over_height(s)
    speed = np.linalg.norm(s.velocity, axis=1)
    return {
        "mean_speed_over_height_per_s": round(float(ratio.mean()), 4),
        "max_speed_over_height_per_s": round(float(ratio.max()), 4),
        "mean_speed_m_s": round(float(speed.mean()), 4),
        "max_speed_m_s": round(float(speed.max()), 4),
        "height_m": [round(float(s.height.min()), 4), round(float(s.height.max()), 4)],
        "max_tilt_deg": round(float(s.tilt_deg.max()), 3),
        "max_body_rate_deg_s": round(float(np.degrees(np.abs(s.body_rates).max())), 3),
    }


def fly(cfg: DictConfig) -> dict:
    """Validate ``cfg``, then simulate and write the flight to ``cfg.out``; returns the run's summary."""
    sim = simulate(cfg)
    plan = sim.plan
    textures = build_texture_source(cfg.textures, int(cfg.seed))  # fails early on a bad texture folder
    check_writable(plan.out, "out")  # a read-only folder fails here, naming it
    with store.writer_lock(plan.out):  # a second writer of the same out= is refused, naming the first
        check_replaceable(plan.out)
        poses = all_render_poses(plan)
        floor, renderer = make_renderer(plan, poses, textures)
        partial = plan.out.parent / f".{plan.out.name}.partial"
        if partial.exists():
            shutil.rmtree(partial)  # a killed run's, never read as a flight
        partial.mkdir(parents=True)
        elapsed, stats = write_flight(cfg, sim, partial, floor, renderer, poses)
        replace_with(partial, plan.out)
    summary = {
        "out": str(plan.out),
        "format": plan.format,
        "camera": plan.camera_name,
        "frames": int(len(plan.frame_ns)),
        "renders_per_frame": plan.renders,
        "render_seconds": round(elapsed, 2),
        "frames_per_s": round(len(plan.frame_ns) / elapsed, 2) if elapsed > 0 else None,
        **stats,
    }
    print(f"data_gen.simulate: {summary['frames']} frames ({plan.format}, camera={plan.camera_name}, "
          f"{plan.renders} renders each) in {elapsed:.1f} s ({summary['frames_per_s']} frames/s) -> {plan.out}; "
          f"|v|/h mean {stats['mean_speed_over_height_per_s']} max {stats['max_speed_over_height_per_s']} 1/s")
    return summary


def check_replaceable(out: Path) -> None:
    """``out`` may be written (``overwrite=true`` was checked with the settings): it is absent, empty, or a flight
    this simulator wrote (its ``provenance.yaml`` says so). Anything else is refused, naming a file in it, so that
    ``overwrite=true`` never deletes a folder that is not a simulated flight."""
    if not out.exists() or not any(out.iterdir()):
        return
    if not out.is_dir():
        raise ConfigError(f"out={str(out)!r} is a file, not a folder")
    marker = out / "provenance.yaml"
    try:
        written_here = yaml.safe_load(marker.read_text()).get("generator") == "data_gen.simulate"
    except (OSError, AttributeError, yaml.YAMLError):
        written_here = False
    if not written_here:
        example = sorted(p.relative_to(out) for p in out.rglob("*") if p.is_file())[:1] or sorted(out.iterdir())[:1]
        raise ConfigError(f"out={str(out)!r} holds files that are not a flight written by data_gen.simulate (e.g. "
                          f"{str(example[0])!r}; no provenance.yaml of it): overwrite=true replaces only such a "
                          "flight; choose another out=")


def replace_with(partial: Path, out: Path) -> None:
    """Put the finished flight ``partial`` at ``out`` (whose earlier flight, if any, is removed only now)."""
    old = out.parent / f".{out.name}.old"
    if old.exists():
        shutil.rmtree(old)
    if out.exists():
        os.replace(out, old)
    os.replace(partial, out)
    if old.exists():
        shutil.rmtree(old)


def write_flight(cfg: DictConfig, sim, folder: Path, floor, renderer, poses) -> tuple[float, dict]:
    """Calibration, IMU, ground truth, range finder and frames into ``folder``, ``provenance.yaml`` last; returns
    the seconds spent rendering and the flight's statistics."""
    plan = sim.plan
    if plan.format == "euroc":
        writer = EurocWriter(folder)
    else:
        writer = UzhFpvWriter(folder, float(cfg.uzh_fpv.timeshift_cam_imu))
    writer.write_calibration(plan.camera, plan.cam_T_imu, fps=float(cfg.camera_timing.fps), imu_cfg=cfg.imu,
                             imu_rate=float(cfg.imu.rate_hz), range_cfg=cfg.range_finder)
    s = plan.states
    writer.write_imu(plan.imu_ns, sim.imu.gyro, sim.imu.accel)
    writer.write_ground_truth(plan.imu_ns, s.position, s.world_R_body, s.velocity, sim.imu.gyro_bias,
                              sim.imu.accel_bias)
    writer.write_range(plan.range_ns, sim.range_m)
    stats = flight_statistics(plan)

    writer.open_frames()
    start = time.perf_counter()
    try:
        bar = tqdm(total=len(plan.frame_ns), unit="frame", disable=not cfg.progress, desc="rendering frames")
        for k, ns in enumerate(plan.frame_ns):
            frame_rng = None if plan.sensor.is_ideal else sensor_rng([int(cfg.seed), k])
            writer.write_frame(k, int(ns), plan.sensor.capture(renderer(poses[k]), plan.exposure_s,
                                                               plan.sensor_gain, frame_rng))
            bar.update(1)
        bar.close()
    finally:
        writer.close()
    elapsed = time.perf_counter() - start
    (folder / "provenance.yaml").write_text(yaml.safe_dump(provenance(plan, floor, stats), sort_keys=True))
    return elapsed, stats


@hydra.main(version_base="1.3", config_path="../conf", config_name="fly")
@reports_errors
def main(cfg: DictConfig) -> None:
    log.debug(OmegaConf.to_yaml(cfg))
    fly(cfg)


__all__ = ["Simulation", "all_render_poses", "fly", "frame_poses", "main", "make_renderer", "simulate"]

if __name__ == "__main__":
    main()
