"""The paper's evaluation protocol: ``python -m posenet_lab.evaluate run=RUN_DIR data.root=DIR``.

Evaluates a trained network (eager, ONNX Runtime, a ``torch.export`` program or compiled by inductor) and
feature-based baselines on any data set, with optional IMU noise and prior pose; writes ``metrics.json`` (a top-level
entry per method: ``network``, ``zero`` and each baseline) and ``predictions.npz`` into ``RUN_DIR/eval/<data set>/``.
"""

from __future__ import annotations

import json
import logging
import math
import time
from collections.abc import Callable
from pathlib import Path

import hydra
import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from torch.utils.data import DataLoader

from posenet_lab.baselines import MATCHERS, FeatureBaseline
from posenet_lab.cli import reports_errors
from posenet_lab.configs import is_whole
from posenet_lab.data import PairDataset
from posenet_lab.geometry import homo8_attitude, homo8_translation, with_translation, without_prior
from posenet_lab.metrics.error_budget import describe
from posenet_lab.metrics.evaluation import method_metrics
from posenet_lab.models.cascade_io import default_intrinsics
from posenet_lab.registry import Registry, UnknownEntryError
from posenet_lab.runs import Run, RunError, load_network, resolve_run, run_config

log = logging.getLogger(__name__)


class EvaluationError(ValueError):
    """A setting or input the evaluation cannot use (the message names it)."""


def dataset_name(root: Path) -> str:
    return f"{root.parent.name}_{root.name}" if root.parent.name else root.name


def noisy_inputs(homo8: torch.Tensor, cfg: DictConfig, generator: torch.Generator) -> torch.Tensor:
    """The pose the methods are given: IMU angles with noise, translation zero or a (noisy) truth prior."""
    attitude = homo8_attitude(homo8)
    if cfg.attitude_noise_deg:
        noise = torch.randn(attitude.shape, generator=generator, dtype=homo8.dtype)
        attitude = attitude + math.radians(float(cfg.attitude_noise_deg)) * noise
    pose = torch.cat([attitude, homo8_translation(homo8)], dim=-1)
    if cfg.prior == "zero":
        return without_prior(pose)
    if cfg.prior == "truth":
        noise = torch.randn(pose.shape[0], 3, generator=generator, dtype=pose.dtype)
        return with_translation(pose, homo8_translation(pose) + float(cfg.prior_noise) * noise)
    raise EvaluationError(f"prior={cfg.prior!r} is unknown; use zero or truth")


# ``(net, workdir) -> (img1, img2, pose) -> t (B, 3)`` numpy: how the network is run.
BACKENDS: Registry[Callable] = Registry("backend", setting="backend")


# A backend builds ``(img1, img2, pose) -> [t (B, 3), sigma (B, 3)?]``: every output of the network as numpy arrays,
# in the order of ``net.output_names``.
@BACKENDS.register("torch")
def torch_backend(net, workdir: Path):
    """Eager PyTorch."""
    from posenet_lab.models.export import as_arrays

    def run(img1, img2, pose):
        with torch.inference_mode():
            return as_arrays(net(img1, img2, pose))
    return run


@BACKENDS.register("onnx")
def onnx_backend(net, workdir: Path):
    """The network exported to ONNX and run by ONNX Runtime (CPU)."""
    from posenet_lab.models.export import export_onnx, onnx_session, run_onnx_all

    session = onnx_session(export_onnx(net, workdir / "model.onnx"))
    return lambda img1, img2, pose: run_onnx_all(session, img1, img2, pose)


@BACKENDS.register("torch_export")
def torch_export_backend(net, workdir: Path):
    """A ``torch.export`` program of the network."""
    from posenet_lab.models.export import as_arrays, export_program

    program = export_program(net, workdir / "model.pt2").module()

    def run(img1, img2, pose):
        with torch.no_grad():
            return as_arrays(program(img1, img2, pose))
    return run


@BACKENDS.register("inductor")
def inductor_backend(net, workdir: Path):
    """The network compiled by ``torch.compile``'s inductor with its weights frozen in (C++ between the kernels on a
    CPU, which needs a C++ compiler); each batch size compiles once on its first call."""
    from posenet_lab.models.export import as_arrays, compile_for_inference

    compiled = compile_for_inference(net)
    return lambda img1, img2, pose: as_arrays(compiled(img1, img2, pose))


def network_runner(run_dir: Path, cfg: DictConfig, workdir: Path):
    """``(img1, img2, pose) -> [t (B, 3), sigma (B, 3)?]`` numpy for the chosen backend, the network (for its image
    size and outputs) and its checkpoint."""
    factory = BACKENDS.get(cfg.backend)
    net, checkpoint = load_network(run_dir, cfg.ckpt)
    return factory(net, workdir), net, checkpoint


def evaluate(cfg: DictConfig) -> dict:
    """Run every method over the data set; returns the metrics written to ``metrics.json``."""
    try:
        BACKENDS.get(cfg.backend)
    except UnknownEntryError as error:
        raise EvaluationError(str(error)) from None
    # baselines=sift (one name, not a list) is taken as [sift] rather than as the letters s, i, f, t.
    names = [cfg.baselines] if isinstance(cfg.baselines, str) else list(cfg.baselines or [])
    for setting in ("data.limit", "window"):
        value = OmegaConf.select(cfg, setting)
        if value is not None and not is_whole(value):
            raise EvaluationError(f"{setting}={value!r} must be a whole number >= 1"
                                  + (" (or null for every pair)" if setting == "data.limit" else ""))
    for n in names:  # every baseline is checked before any work (the registry's message lists those available)
        try:
            MATCHERS.get(n)
        except UnknownEntryError as error:
            raise EvaluationError(str(error)) from None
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

    runner, net, checkpoint = None, None, None
    if run_dir is not None:
        if not (run_dir / "checkpoints").exists():
            raise RunError(f"run folder {str(run_dir)!r} has no checkpoints/ folder (train it first)")
        runner, net, checkpoint = network_runner(run_dir, cfg, out)
        if tuple(dataset.image_hw) != tuple(net.image_hw):
            raise EvaluationError(
                f"data.root={str(root)!r} has images of {dataset.image_hw[0]}x{dataset.image_hw[1]} but the run's "
                f"model {net.name!r} takes {net.image_hw[0]}x{net.image_hw[1]}"
            )
    # The camera the network was built for, or the 90° camera of the data's image size for baselines alone.
    K = net.K.double().numpy() if net is not None else default_intrinsics(dataset.image_hw, None).matrix().numpy()
    limit = int(cfg.data.limit) if cfg.data.limit else len(dataset)
    indices = list(range(min(limit, len(dataset))))
    loader = DataLoader(torch.utils.data.Subset(dataset, indices), batch_size=int(cfg.batch_size), shuffle=False)

    generator = torch.Generator().manual_seed(int(cfg.seed))
    baselines = {n: FeatureBaseline(n, bool(cfg.equalize), int(cfg.max_matches), float(cfg.ransac.threshold_px),
                                    int(cfg.ransac.iterations), int(cfg.seed)) for n in names}
    truth, inputs, index = [], [], []
    predictions = {"network": [], **{n: [] for n in names}}
    sigmas = []  # the network's predicted standard deviations, when it has an uncertainty head
    failures = {n: [] for n in names}
    seconds = {"network": [], **{n: [] for n in names}}
    for batch in loader:
        pose = noisy_inputs(batch["homo8"].double(), cfg, generator).float()
        truth.append(batch["homo8"].double().numpy())
        inputs.append(pose.numpy())
        index.append(batch["index"].numpy())
        if runner is not None:
            start = time.perf_counter()
            outputs = runner(batch["img1"], batch["img2"], pose)
            seconds["network"].append((time.perf_counter() - start, len(pose)))
            predictions["network"].append(outputs[0])
            if len(outputs) > 1:
                sigmas.append(outputs[1])
        img1 = (batch["img1"][:, 0] * 255).round().to(torch.uint8).numpy()
        img2 = (batch["img2"][:, 0] * 255).round().to(torch.uint8).numpy()
        for n, baseline in baselines.items():
            for i in range(len(pose)):
                start = time.perf_counter()
                estimate = baseline.estimate(img1[i], img2[i], pose[i].double().numpy(), K)
                seconds[n].append((time.perf_counter() - start, 1))
                predictions[n].append(estimate.t_cam2[None])
                failures[n].append(not estimate.ok)
    truth_all = np.concatenate(truth)
    index_all = np.concatenate(index)
    sources = dataset.sources()
    sources = None if sources is None else [sources[i] for i in index_all]
    window = int(cfg.window)
    results: dict = {"data": str(root), "pairs": len(truth_all), "target": cfg.data.target,
                     "attitude_noise_deg": float(cfg.attitude_noise_deg), "prior": cfg.prior, "window": window}
    arrays = {"homo8_true": truth_all, "pose_input": np.concatenate(inputs), "index": index_all}
    methods = {"zero": (np.zeros((len(truth_all), 3)), None, None)}
    if runner is not None:
        methods["network"] = (np.concatenate(predictions["network"]), None, seconds["network"])
        results["run"] = str(run_dir)
        results["checkpoint"] = str(checkpoint)
        results["backend"] = cfg.backend
    for n in names:
        methods[n] = (np.concatenate(predictions[n]), np.array(failures[n]), seconds[n])
    for method, (t_pred, failed, timing) in methods.items():
        results[method] = method_metrics(t_pred, truth_all, failed, timing, window, sources, index_all)
        arrays[f"t_{method}"] = t_pred
        if failed is not None:
            arrays[f"failed_{method}"] = failed
    if sigmas:
        arrays["sigma_network"] = np.concatenate(sigmas)
        results["network"]["uncertainty"] = network_uncertainty(arrays, net, window, out, name)
    if cfg.plots is True or (cfg.plots == "auto" and cfg.data.format == "native" and _is_sweep(root)):
        from posenet_lab.reporting.sweep_plots import sweep_plots

        results["plots"] = [str(p) for p in sweep_plots(root, arrays, methods, out, window)]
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
    return results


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
