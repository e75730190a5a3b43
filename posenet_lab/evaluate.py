"""The paper's evaluation protocol: ``python -m posenet_lab.evaluate run=RUN_DIR data.root=DIR``.

Evaluates a trained network (eager, ONNX Runtime, a ``torch.export`` program or compiled by inductor) and
feature-based baselines on any data set, with optional IMU noise and prior pose; writes ``metrics.json`` (a top-level
entry per method: ``network``, ``zero`` and each baseline) and ``predictions.npz`` into ``RUN_DIR/eval/<data set>/``.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import time
from pathlib import Path

import hydra
import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from torch.utils.data import DataLoader

from posenet_lab.cli import reports_errors
from posenet_lab.configs import is_whole
from posenet_lab.data import PairDataset
from posenet_lab.data.store import writer_lock
from posenet_lab.geometry import homo8_attitude, homo8_translation, with_translation, without_prior
from posenet_lab.metrics.error_budget import describe
from posenet_lab.metrics.pair_epe import method_metrics
from posenet_lab.models.cascade_io import default_intrinsics
from posenet_lab.methods import MethodError, MethodSettings, Pair, Prior, build_method, camera_of, method_names
from posenet_lab.runs import Run, RunError, resolve_run, run_config

log = logging.getLogger(__name__)


class EvaluationError(ValueError):
    """A setting or input the evaluation cannot use (the message names it)."""


def dataset_name(root: Path) -> str:
    return f"{root.parent.name}_{root.name}" if root.parent.name else root.name


def noisy_inputs(homo8: torch.Tensor, cfg: DictConfig, prior: Prior, generator: torch.Generator) -> torch.Tensor:
    """The pose the methods are given: IMU angles with noise, translation zero or a (noisy) truth prior."""
    attitude = homo8_attitude(homo8)
    if cfg.attitude_noise_deg:
        noise = torch.randn(attitude.shape, generator=generator, dtype=homo8.dtype)
        attitude = attitude + math.radians(float(cfg.attitude_noise_deg)) * noise
    pose = torch.cat([attitude, homo8_translation(homo8)], dim=-1)
    if prior is Prior.ZERO:
        return without_prior(pose)
    noise = torch.randn(pose.shape[0], 3, generator=generator, dtype=pose.dtype)
    return with_translation(pose, homo8_translation(pose) + float(cfg.prior_noise) * noise)


def evaluate(cfg: DictConfig) -> dict:
    """Check every setting, build the methods, run them over the data set, score and write; returns the metrics
    written to ``metrics.json``."""
    prior, names, settings = checked_settings(cfg)
    root = Path(cfg.data.root)
    dataset = PairDataset(root, cfg.data.format, cfg.data.target, bool(cfg.data.get("skip_incomplete", False)))
    run_dir = resolve_run(cfg.run)
    name = cfg.data.name or dataset_name(root)
    out = Path(cfg.out) if cfg.out else (run_dir / "eval" / name if run_dir else Path("outputs/eval") / name)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise EvaluationError(f"cannot write the evaluation into {str(out)!r} ({error.strerror or error})"
                              + ("" if cfg.out else "; the run folder may be read-only: pass out=DIR")) from None
    with writer_lock(out):  # a second evaluation into the same folder at once is refused, naming the first
        methods = build_methods(names, dataclasses.replace(settings, run=run_dir, workdir=out), dataset)
        collected = run_methods(methods, dataset, cfg, prior)
        results, arrays, summary = score(collected, methods, dataset, cfg, prior, out, name)
        np.savez_compressed(out / "predictions.npz", **arrays)
        (out / "metrics.json").write_text(json.dumps(results, indent=2) + "\n")
    log.info("wrote %s", out / "metrics.json")
    # Side effects after the results. With out= given, nothing is written into the run folder (it may be read-only).
    tensorboard = (out / "tensorboard") if cfg.out else (Run(run_dir).tensorboard_dir if run_dir else None)
    if run_dir is not None and (cfg.out or tensorboard.exists()):
        try:
            log_to_tensorboard(Run(run_dir), name, results, list(methods), tensorboard)
        except OSError as error:
            log.warning("the evaluation is in %s, but not in the run's TensorBoard (%s)", out, error)
    print_summary(out, results, list(methods))
    return results


def checked_settings(cfg: DictConfig) -> tuple[Prior, list[str], MethodSettings]:
    """The prior, the methods asked for and their settings, every one checked before any work (the message names
    the setting)."""
    try:
        prior = Prior.parse(cfg.prior, (Prior.ZERO, Prior.TRUTH))
        names = method_names(cfg.baselines)
        settings = MethodSettings.from_config(cfg, None, Path("."))
    except MethodError as error:
        raise EvaluationError(str(error)) from None
    for setting in ("data.limit", "window"):
        value = OmegaConf.select(cfg, setting)
        if value is not None and not is_whole(value):
            raise EvaluationError(f"{setting}={value!r} must be a whole number >= 1"
                                  + (" (or null for every pair)" if setting == "data.limit" else ""))
    return prior, names, settings


def build_methods(names: list[str], settings: MethodSettings, dataset: PairDataset) -> dict:
    """``zero``, the run's ``network`` (checked to take the data's image size) and the methods ``names``."""
    methods = {"zero": build_method("zero", settings)}
    run_dir = settings.run
    if run_dir is not None:
        if not (run_dir / "checkpoints").exists():
            raise RunError(f"run folder {str(run_dir)!r} has no checkpoints/ folder (train it first)")
        methods["network"] = network = build_method("network", settings)
        if tuple(dataset.image_hw) != tuple(network.net.image_hw):
            raise EvaluationError(
                f"data.root={str(dataset.root)!r} has images of {dataset.image_hw[0]}x{dataset.image_hw[1]} but the "
                f"run's model {network.net.name!r} takes {network.net.image_hw[0]}x{network.net.image_hw[1]}"
            )
    for n in names:
        if n not in methods:
            methods[n] = build_method(n, settings)
    return methods


def run_methods(methods: dict, dataset: PairDataset, cfg: DictConfig, prior: Prior) -> dict:
    """Every method on every batch of the (first ``data.limit``) pairs: per method its ``t``, failures, timings and
    (the network's) sigma, and the truth, inputs and indices of the pairs."""
    # The camera the network was built for, or the 90° camera of the data's image size for baselines alone.
    K = camera_of(methods, default_intrinsics(dataset.image_hw, None)).matrix().numpy()
    limit = int(cfg.data.limit) if cfg.data.limit else len(dataset)
    indices = list(range(min(limit, len(dataset))))
    loader = DataLoader(torch.utils.data.Subset(dataset, indices), batch_size=int(cfg.batch_size), shuffle=False)
    generator = torch.Generator().manual_seed(int(cfg.seed))
    out = {key: [] for key in ("truth", "inputs", "index", "sigma")}
    out.update({key: {n: [] for n in methods} for key in ("t", "failed", "seconds")})
    for batch in loader:
        homo8 = batch["homo8"].double()
        pose = noisy_inputs(homo8, cfg, prior, generator).float()
        out["truth"].append(homo8.numpy())
        out["inputs"].append(pose.numpy())
        out["index"].append(batch["index"].numpy())
        pair = Pair(batch["img1"], batch["img2"], K, homo8_translation(homo8).numpy())
        for n, method in methods.items():
            start = time.perf_counter()
            estimate = method.estimate(pair, pose)
            out["seconds"][n].append((time.perf_counter() - start, len(pair)))
            out["t"][n].append(estimate.t)
            out["failed"][n].append(~estimate.ok)
            if n == "network" and estimate.sigma is not None:
                out["sigma"].append(estimate.sigma)
    return out


def score(collected: dict, methods: dict, dataset: PairDataset, cfg: DictConfig, prior: Prior, out: Path,
          name: str) -> tuple[dict, dict, dict]:
    """``metrics.json``'s content, ``predictions.npz``'s arrays and per method ``(t, failed, timing)``."""
    truth = np.concatenate(collected["truth"])
    index = np.concatenate(collected["index"])
    sources = dataset.sources()
    sources = None if sources is None else [sources[i] for i in index]
    window = int(cfg.window)
    results: dict = {"data": str(dataset.root), "pairs": len(truth), "target": cfg.data.target,
                     "attitude_noise_deg": float(cfg.attitude_noise_deg), "prior": prior.value, "window": window}
    arrays = {"homo8_true": truth, "pose_input": np.concatenate(collected["inputs"]), "index": index}
    if "network" in methods:
        results.update(run=methods["network"].provenance["run"], checkpoint=str(methods["network"].checkpoint),
                       backend=cfg.backend)
    summary = {n: (np.concatenate(collected["t"][n]), np.concatenate(collected["failed"][n]),
                   collected["seconds"][n]) for n in methods}
    for method, (t_pred, failed, timing) in summary.items():
        results[method] = method_metrics(t_pred, truth, failed, timing, window, sources, index)
        arrays[f"t_{method}"] = t_pred
        arrays[f"failed_{method}"] = failed
    if collected["sigma"]:
        arrays["sigma_network"] = np.concatenate(collected["sigma"])
        results["network"]["uncertainty"] = network_uncertainty(arrays, methods["network"].net, window, out, name)
    root = Path(dataset.root)
    if cfg.plots is True or (cfg.plots == "auto" and cfg.data.format == "native" and _is_sweep(root)):
        from posenet_lab.reporting.sweep_plots import sweep_plots

        results["plots"] = [str(p) for p in sweep_plots(root, arrays, summary, out, window)]
    return results, arrays, summary


def print_summary(out: Path, results: dict, methods: list[str]) -> None:
    """``EVAL_DIR`` and one line per method (and the network's sigma and error budget)."""
    print(f"EVAL_DIR {out}")
    if "uncertainty" in results.get("network", {}):
        u = results["network"]["uncertainty"]
        print(f"  sigma: coverage 1 sigma {np.round(u['coverage_1sigma'], 3).tolist()}, 2 sigma "
              f"{np.round(u['coverage_2sigma'], 3).tolist()} (Gaussian 0.683, 0.954); NLL {u['nll']:.3f}; "
              f"Spearman corr(sigma, |error|) {u['corr_sigma_abs_error']['spearman']}; "
              f"corr(|sigma|, speed) {u['corr_sigma_speed']['spearman']}")
    for method in methods:
        r = results[method]
        print(f"  {method:10s} std {np.round(r['epe_std'], 5).tolist()}  median|e| "
              f"{np.round(r['epe_median_abs'], 5).tolist()}  inliers {r['inlier_rate']:.3f}  "
              f"failures {r['failure_rate']:.3f}")
    if "network" in results:
        print(f"  network: {describe(results['network']['error_budget'])}")


def network_uncertainty(arrays: dict, net, window: int, out: Path, data_name: str) -> dict:
    """The scores of the network's predicted sigma (:mod:`posenet_lab.metrics.uncertainty`) and ``calibration.png``."""
    from posenet_lab.geometry import homo8_translation
    from posenet_lab.metrics import epe_world
    from posenet_lab.metrics.inliers import inlier_mask
    from posenet_lab.metrics.uncertainty import plot_calibration, uncertainty_metrics

    truth = torch.as_tensor(arrays["homo8_true"])
    t_pred = arrays["t_network"].astype(np.float64)
    epe = epe_world(torch.as_tensor(t_pred), truth).numpy()
    truth_world = -epe_world(torch.zeros(len(t_pred), 3, dtype=torch.float64), truth).numpy()
    metrics = uncertainty_metrics(t_pred, arrays["sigma_network"].astype(np.float64),
                                  homo8_translation(truth).numpy(), epe, truth_world,
                                  getattr(net.scale_head, "distribution", "gaussian"), window,
                                  inlier_mask(epe, truth_world, window))
    metrics["plot"] = str(plot_calibration(out / "calibration.png", metrics, f"{data_name}: calibration of sigma"))
    return metrics


TENSORBOARD_KEYS = ("epe_std", "epe_median_abs")


def log_to_tensorboard(run: Run, data_name: str, results: dict, methods: list[str], log_dir: Path) -> None:
    """The evaluation beside the run's training curves (``tensorboard --logdir RUN_DIR``), in
    ``<log_dir>/eval_<data set>`` (``RUN_DIR/tensorboard``; ``OUT/tensorboard`` with ``out=``): one HParams row
    (the run's settings and the evaluation's, with the network's numbers as columns), the network's numbers as
    scalars at the run's last step, and every method's numbers as one Markdown table (TEXT tab) rather than a chart
    per number."""
    from torch.utils.tensorboard import SummaryWriter
    from torch.utils.tensorboard.summary import hparams as hparams_summary

    from posenet_lab.training.loggers import run_hparams

    step = int(run.metrics().get("global_step") or 0)
    scalars = {}
    if "network" in results:
        n = results["network"]
        scalars = {f"eval/{key}_{axis}": float(v) for key in TENSORBOARD_KEYS for axis, v in zip("xyz", n[key])}
        scalars.update({"eval/inlier_rate": float(n["inlier_rate"]), "eval/failure_rate": float(n["failure_rate"])})
    settings = run_hparams(OmegaConf.to_container(run.config, resolve=False))
    settings.update({"eval.data": data_name, "eval.backend": str(results.get("backend", "-")),
                     "eval.prior": str(results["prior"]), "eval.attitude_noise_deg": results["attitude_noise_deg"]})
    rows = ["| method | inlier rate | failure rate | EPE std (x, y, z) | median abs EPE (x, y, z) |",
            "|---|---|---|---|---|"]
    for method in methods:
        m = results[method]
        rows.append(f"| {method} | {m['inlier_rate']:.4f} | {m['failure_rate']:.4f} | "
                    f"{', '.join(f'{v:.3e}' for v in m['epe_std'])} | "
                    f"{', '.join(f'{v:.3e}' for v in m['epe_median_abs'])} |")
    with SummaryWriter(str(log_dir / f"eval_{data_name}")) as writer:
        for tag, value in scalars.items():
            writer.add_scalar(tag, value, step)
        writer.add_text(f"eval/{data_name}", "\n".join(rows), step)
        for summary in hparams_summary(settings, scalars):
            writer.file_writer.add_summary(summary)


def _is_sweep(root: Path) -> bool:
    try:
        import zarr

        config = zarr.open_group(str(root), mode="r").attrs.get("config", {})
        return str(config.get("data_gen", {}).get("name", "")).endswith("sweep")
    except Exception:  # noqa: BLE001 - a folder without readable attributes is simply not a sweep
        return False


@hydra.main(version_base="1.3", config_path="../conf", config_name="evaluate")
@reports_errors
def main(cfg: DictConfig) -> None:
    if cfg.run:
        run_config(resolve_run(cfg.run))  # fails early, naming the folder, when it is not a run
    evaluate(cfg)


if __name__ == "__main__":
    main()
