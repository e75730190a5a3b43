"""``python -m posenet_lab.vio run=RUN_DIR sequence=DIR [measurement=network|sift|none] [baselines=[none,sift]]
[vio.*=...]``: the VIO along a recorded flight, each estimator on the same frames and attitude (``conf/vio.yaml``).

Writes ``RUN_DIR/vio/<sequence>/`` (or ``out=``): ``metrics.json`` (per estimator: see :mod:`posenet_lab.vio.metrics`;
update counts; time per frame), ``<estimator>.tum`` (estimated IMU pose) and ``ground_truth.tum`` (TUM format, for
``evo_ape`` / ``evo_rpe`` too), ``<estimator>_states.csv``, ``velocity.png`` and ``trajectory.png``.
"""

from __future__ import annotations

import dataclasses
import json
import logging
from pathlib import Path

import hydra
import numpy as np
from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm

from posenet_lab.cli import check_writable, reports_errors
from posenet_lab.configs import CONF_DIR, frame_selection, mapping_of
from posenet_lab.flight.attitude import build_attitude
from posenet_lab.flight.output import check_output_belongs_to
from posenet_lab.geometry import Intrinsics
from posenet_lab.methods import MethodError, MethodSettings, camera_of
from posenet_lab.runs import resolve_run
from posenet_lab.sequences import open_sequence
from posenet_lab.sequences.undistort import Resampler

from .estimator import VioSettings, check_inputs, run_estimator, settings_from
from .measurements import VioError, build_vision, measure_with, measurement_names, needs_truth
from .metrics import plot_tracks, track_metrics, truth_at, write_states, write_tum

log = logging.getLogger(__name__)


def vio(cfg: DictConfig) -> dict:
    """Check every setting and input, run every estimator, write the results; returns ``metrics.json``'s content."""
    names, settings, method_settings, run_dir, frames = checked_settings(cfg)
    attitude_source = build_attitude(str(cfg.attitude), mapping_of(cfg, "attitude_settings"))
    sequence = open_sequence(cfg.sequence, cfg.sequence_format, **mapping_of(cfg, "sequence_settings"))
    check_inputs(sequence, "the VIO")
    out = Path(cfg.out) if cfg.out else (run_dir if run_dir else Path("outputs")) / "vio" / sequence.name
    try:
        check_output_belongs_to(out, sequence.source, "vio")
    except ValueError as error:
        raise VioError(str(error)) from None
    check_writable(out, "out")  # before the filters run: a read-only folder fails here, naming it
    method_settings = dataclasses.replace(method_settings, run=run_dir, workdir=out / "work")
    visions = {name: build_vision(name, method_settings) for name in sorted(names, key=lambda n: n != "network")}
    target = camera_of({n: m for n, m in visions.items() if m is not None}, Intrinsics())

    world_R_imu = attitude_source.estimate(sequence).at(sequence.imu.t)
    tracks = run_tracks(names, visions, sequence, world_R_imu, settings, Resampler(sequence.camera, target), frames,
                        target, progress=cfg.get("progress", True))
    metrics = {"sequence": str(sequence.source), "name": sequence.name, "format": sequence.format,
               "attitude": str(cfg.attitude), "settings": OmegaConf.to_container(cfg.vio, resolve=True),
               "frame_interval_ms": float(np.median(np.diff(sequence.frames.t)) * 1e3),
               "provenance": vision_provenance(visions, settings.predicted_sigma)}
    for name, track in tracks.items():
        metrics[name] = track_metrics(track, sequence)
    write_outputs(out, tracks, sequence, metrics, bool(cfg.plots))
    print_summary(out, metrics, list(tracks))
    return metrics


def checked_settings(cfg: DictConfig) -> tuple[list[str], VioSettings, MethodSettings, Path | None, tuple]:
    """The estimators' names, the filter's and the methods' settings, the run folder and the frames, each checked (an
    invalid one fails here, before the flight is read)."""
    names = measurement_names(cfg.measurement, cfg.baselines)
    settings = settings_from(cfg)
    try:
        frames = frame_selection(cfg, with_step=False)
    except ValueError as error:
        raise VioError(str(error)) from None
    try:
        method_settings = MethodSettings.from_config(cfg, None, Path("."))
    except MethodError as error:
        raise VioError(str(error)) from None
    run_dir = resolve_run(cfg.run)
    if "network" in names and run_dir is None:
        raise VioError("measurement=network needs run=RUN_DIR (a trained network); pass run=, or measurement=sift / "
                       "none with baselines=[] to run without one")
    return names, settings, method_settings, run_dir, frames


def run_tracks(names: list[str], visions: dict, sequence, world_R_imu: np.ndarray, settings: VioSettings,
               resample: Resampler, frames: tuple[int, int | None], target: Intrinsics, progress: bool) -> dict:
    """One filter run per estimator along the same frames and attitude: ``{name: Track}``."""
    K = target.matrix().numpy()
    tracks = {}
    for name in names:
        vision = visions[name]
        measure = None if vision is None else measure_with(vision, K, settings.predicted_sigma)
        bar = tqdm(total=len(sequence.frames), desc=name, unit="frame", disable=not progress)
        tracks[name] = run_estimator(name, sequence, world_R_imu, measure, settings, resample, frames,
                                     progress=lambda done, total: bar.update(1), with_truth=needs_truth(vision))
        bar.close()
    return tracks


def write_outputs(out: Path, tracks: dict, sequence, metrics: dict, plots: bool) -> None:
    """Each track in TUM format and as states, the ground truth at the first track's times, ``metrics.json`` and
    (``plots``) the figures."""
    out.mkdir(parents=True, exist_ok=True)
    for name, track in tracks.items():
        write_tum(out / f"{name}.tum", track.t, track.position, track.world_R_body)
        write_states(out / f"{name}_states.csv", track)
    if sequence.ground_truth is not None:
        first = next(iter(tracks.values()))
        truth = truth_at(sequence, first.t)
        write_tum(out / "ground_truth.tum", first.t, truth["position"], truth["world_R_imu"])
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    if plots:
        plot_tracks(out, tracks, sequence)


def print_summary(out: Path, metrics: dict, names: list[str]) -> None:
    """``VIO_DIR`` and one line per estimator: time per frame and, with a ground truth, its errors."""
    print(f"VIO_DIR {out}")
    for name in names:
        m = metrics[name]
        line = f"  {name:8s} time/frame {m['time_per_frame_ms']['mean']:.2f} ms"
        if "rmse_v_over_d" in m:
            v = [round(m[f"rmse_v_over_d_{a}"], 4) for a in "xyz"]
            u = [round(m[f"rmse_velocity_m_s_{a}"], 4) for a in "xyz"]
            drift = "-" if m["drift_percent"] is None else f"{m['drift_percent']:.2f} %"
            aligned = m.get("ape_yaw_aligned_rmse_m")
            line += (f"  RMSE v/d {v} 1/s  velocity {u} m/s  height {m['rmse_height_m']:.4f} m  "
                     f"drift {drift}  APE {m['ape_rmse_m']:.3f} m"
                     + ("" if aligned is None else f" ({aligned:.3f} m position-and-yaw aligned)"))
        print(line)


def vision_provenance(visions: dict, use_sigma: bool) -> dict:
    """What ran each vision measurement (the network's run, checkpoint, file and noise), for ``metrics.json``."""
    out = {}
    for name, method in visions.items():
        if method is not None and method.provenance:
            entry = dict(method.provenance)
            if name == "network":
                entry["measurement_noise"] = ("predicted sigma" if use_sigma and "sigma" in method.output_names
                                              else "vio.noise.translation")
            out[name] = entry
    return out


@hydra.main(version_base="1.3", config_path=str(CONF_DIR), config_name="vio")
@reports_errors
def main(cfg: DictConfig) -> None:
    vio(cfg)


__all__ = ["main", "settings_from", "vio"]
