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
import shutil
import time

import hydra
import numpy as np
import yaml
from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm

from posenet_lab import __version__
from posenet_lab.cli import reports_errors

from . import render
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
    config = OmegaConf.to_container(plan.cfg, resolve=True)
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
    poses = all_render_poses(plan)
    floor, renderer = make_renderer(plan, poses, textures)

    if plan.out.exists() and cfg.overwrite:
        shutil.rmtree(plan.out)
    plan.out.mkdir(parents=True, exist_ok=True)
    if plan.format == "euroc":
        writer = EurocWriter(plan.out)
    else:
        writer = UzhFpvWriter(plan.out, float(cfg.uzh_fpv.timeshift_cam_imu))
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
            writer.write_frame(k, int(ns), render.to_uint8(renderer(poses[k])))
            bar.update(1)
        bar.close()
    finally:
        writer.close()
    elapsed = time.perf_counter() - start
    (plan.out / "provenance.yaml").write_text(yaml.safe_dump(provenance(plan, floor, stats), sort_keys=True))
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


@hydra.main(version_base="1.3", config_path="../conf", config_name="fly")
@reports_errors
def main(cfg: DictConfig) -> None:
    log.debug(OmegaConf.to_yaml(cfg))
    fly(cfg)


__all__ = ["Simulation", "all_render_poses", "fly", "frame_poses", "main", "make_renderer", "simulate"]

if __name__ == "__main__":
    main()
