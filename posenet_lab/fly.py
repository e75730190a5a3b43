"""The network along a flight: ``python -m posenet_lab.fly run=RUN_DIR sequence=DIR [attitude=madgwick|truth]
[prior=zero|previous|truth] [backend=...] [baselines=[sift,...]] [equalize=true]``.

Writes ``RUN_DIR/fly/<sequence>/prior_<prior>_attitude_<attitude>[_eq]/`` (baselines on equalised frames are
called ``<name>_eq``): ``metrics.json`` (per method: RMSE of the distance-scaled world velocity per
axis, failure rate, frames/s; the attitude's tilt error), ``predictions.csv`` (per pair) and ``v_over_d.png``
(the paper's Fig. "flight04"). See :mod:`posenet_lab.flight.replay` for the conventions. With ``prior=truth`` a method
``oracle`` (the ground-truth translation as the prediction) checks them: its RMSE must be about zero.
"""

from __future__ import annotations

import dataclasses
import json
import logging
from pathlib import Path

import hydra
import numpy as np
import torch
from omegaconf import DictConfig

from posenet_lab.baselines import MATCHERS as FEATURES
from posenet_lab.cli import check_writable, reports_errors
from posenet_lab.configs import frame_selection, mapping_of
from posenet_lab.flight.attitude import build_attitude
from posenet_lab.flight.conventions import PASS_RATIO
from posenet_lab.flight.output import check_output_belongs_to
from posenet_lab.flight.replay import attitude_metrics, flight_metrics, plot_flight, run_flight, write_predictions
from posenet_lab.geometry import Intrinsics
from posenet_lab.methods import MethodError, MethodSettings, Prior, build_method, camera_of, method_names
from posenet_lab.runs import Run, resolve_run
from posenet_lab.sequences import open_sequence

log = logging.getLogger(__name__)


class FlightError(ValueError):
    """A setting or input the flight evaluation cannot use (the message names it)."""


def fly(cfg: DictConfig) -> dict:
    """Check every setting, open the flight, run every method, score and write; returns what ``metrics.json``
    holds."""
    prior, names, settings, frames = checked_settings(cfg)
    attitude_source = build_attitude(str(cfg.attitude), mapping_of(cfg, "attitude_settings"))
    run_dir = resolve_run(cfg.run)
    if run_dir is not None:
        Run(run_dir).checkpoint(cfg.ckpt)  # a run without checkpoints fails here, naming the folder
    sequence = open_sequence(cfg.sequence, cfg.sequence_format, **mapping_of(cfg, "sequence_settings"))
    variant = f"prior_{prior.value}_attitude_{cfg.attitude}" + ("_eq" if cfg.equalize else "")
    out = Path(cfg.out) if cfg.out else (Run(run_dir).path if run_dir else Path("outputs")) / "fly" / \
        sequence.name / variant
    try:
        check_output_belongs_to(out, sequence.source, "fly")
    except ValueError as error:
        raise FlightError(str(error)) from None
    check_writable(out, "out")  # before the flight is run: a read-only folder fails here, naming it
    methods = build_methods(names, dataclasses.replace(settings, run=run_dir, workdir=out / "work"), prior,
                            bool(cfg.equalize), sequence)
    target = camera_of(methods, Intrinsics())

    world_R_imu = attitude_source.estimate(sequence).at(sequence.frames.t)
    cam_R_world = sequence.cam_R_imu @ world_R_imu.transpose(0, 2, 1)
    with torch.inference_mode():
        result = run_flight(sequence, cam_R_world, methods, target, prior, frames)
    truth = result["truth"]
    world_R_cam2 = truth.world_R_cam2 if truth is not None else cam_R_world[result["second"]].transpose(0, 2, 1)
    metrics = {"sequence": str(sequence.source), "format": sequence.format, "name": sequence.name,
               "prior": prior.value, "equalize": bool(cfg.equalize),
               "attitude": attitude_metrics(sequence, world_R_imu, str(cfg.attitude),
                                            np.union1d(result["first"], result["second"])),
               "target_camera": {"fx": target.fx, "fy": target.fy, "cx": target.cx, "cy": target.cy,
                                 "width": target.width, "height": target.height},
               "conventions": result["conventions"],
               **flight_metrics(result, world_R_cam2)}
    if "network" in methods:
        metrics["run"] = str(run_dir)
        metrics["backend"] = str(cfg.backend)
    out.mkdir(parents=True, exist_ok=True)
    write_predictions(out / "predictions.csv", result, sequence.frames.t, world_R_cam2)
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    if cfg.plots:
        plot_flight(out / "v_over_d.png", result, sequence.frames.t, world_R_cam2,
                    f"{sequence.name}: v/d per world axis (prior={cfg.prior}, attitude={cfg.attitude})")
    print_summary(out, metrics, list(methods))
    return metrics


def checked_settings(cfg: DictConfig) -> tuple[Prior, list[str], MethodSettings, tuple]:
    """The prior, the methods asked for, their settings and the frames ``(start, stop, step)``, checked before any
    work (the message names them)."""
    try:
        return (Prior.parse(cfg.prior), method_names(cfg.baselines), MethodSettings.from_config(cfg, None, Path(".")),
                frame_selection(cfg))
    except (MethodError, ValueError) as error:
        raise FlightError(str(error)) from None


def build_methods(names: list[str], settings: MethodSettings, prior: Prior, equalize: bool, sequence) -> dict:
    """The run's ``network``, the methods ``names`` (feature methods on equalised frames called ``<name>_eq``),
    ``zero``, and with ``prior=truth`` the ``oracle``; each built once."""
    methods = {}
    if settings.run is not None:
        methods["network"] = build_method("network", settings)
    for name in names + ["zero"] + (["oracle"] if prior is Prior.TRUTH else []):
        shown = f"{name}_eq" if equalize and name in FEATURES.names() else name
        if shown not in methods:
            methods[shown] = build_method(name, settings)
    if "oracle" in methods and sequence.ground_truth is None:
        raise FlightError(f"the method oracle needs ground truth; sequence {sequence.name!r} has none")
    return methods


def print_summary(out: Path, metrics: dict, methods: list[str]) -> None:
    """``FLY_DIR``, the conventions check (with a ground truth) and one line per method."""
    print(f"FLY_DIR {out}")
    check = metrics.get("conventions")
    if check and check["pairs"]:
        verdict = "passed" if check["passed"] else "FAILED: a frame, extrinsic or clock convention is off"
        print(f"  conventions: the ground-truth warp leaves {check['ratio']:.3f} of the derotated photometric error "
              f"over {check['pairs']} moving pairs (at most {PASS_RATIO}: {verdict})")
    for name in methods:
        m = metrics[name]
        rmse = [m.get(f"rmse_v_over_d_{a}") for a in "xyz"]
        shown = np.round(rmse, 4).tolist() if None not in rmse else "-"
        print(f"  {name:10s} RMSE v/d {shown}  failures {m['failure_rate']:.3f}")


@hydra.main(version_base="1.3", config_path="../conf", config_name="fly_eval")
@reports_errors
def main(cfg: DictConfig) -> None:
    fly(cfg)


if __name__ == "__main__":
    main()
