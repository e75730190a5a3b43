"""The run folder, shared by train, evaluate, export and report.

A run folder (``RUN_DIR``) holds::

    config.yaml           the run's resolved config, written by ``train()`` before any work (the model is always
                          rebuilt from it, never from today's defaults); older runs have only .hydra/config.yaml
    checkpoints/          epoch_NNN.ckpt (the best by val/epe) and last.ckpt; calibrated.ckpt (a checkpoint with a
                          recalibrated sigma, written by posenet_lab.calibrate beside calibration/)
    metrics.json          the final and test metrics
    export/               model.onnx, model.pt2, model.torchscript.pt, io.json, README.md
    eval/<data set>/      metrics.json, predictions.npz and plots of each evaluation
    tensorboard/, csv/    the loggers' files
    figures/              the validation pair of every few epochs
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path

import torch
import yaml
from hydra.utils import get_class, instantiate
from omegaconf import DictConfig, OmegaConf
from torch import nn

from posenet_lab.errors import RunError
from posenet_lab.models.deploy import (
    export_onnx,
    export_program,
    export_torchscript,
    max_difference,
    onnx_session,
)

CONFIG_FILE = "config.yaml"
HYDRA_CONFIG = Path(".hydra") / "config.yaml"
ONNX_TOLERANCE = 1e-4
CALIBRATED_CHECKPOINT = "calibrated.ckpt"
PRETRAINED_PREFIX = "pretrained/"
PRETRAINED_DIR = Path(__file__).parent / "pretrained"  # shipped: <name>/config.yaml, weights.pt, manifest.json, README
PRETRAINED_WEIGHTS = "weights.pt"
PRETRAINED_RUNS = Path("outputs/runs/pretrained")


def pretrained_names() -> list[str]:
    """The networks shipped with the package (``run=pretrained/<name>``)."""
    return sorted(p.name for p in PRETRAINED_DIR.iterdir() if (p / PRETRAINED_WEIGHTS).is_file()) \
        if PRETRAINED_DIR.is_dir() else []


def resolve_run(value: str | Path | None) -> Path | None:
    """The run folder that ``run=`` names: a path, or ``pretrained/<name>`` for a network shipped with the package
    (a local folder of that name wins). A shipped network becomes a run folder under ``outputs/runs/pretrained/``
    on first use, so that evaluations, flights and exports are written there and never into the package."""
    if value is None or str(value) == "":
        return None
    path = Path(value)
    text = str(value)
    if text.startswith(PRETRAINED_PREFIX) and not path.exists():
        return materialise_pretrained(text[len(PRETRAINED_PREFIX):].strip("/"))
    return path


def materialise_pretrained(name: str, into: Path | None = None) -> Path:
    """``<into>/<name>/`` (default ``outputs/runs/pretrained``) as a run folder: the shipped ``config.yaml`` and the
    weights as ``checkpoints/pretrained.ckpt``, checked against the manifest's SHA-256; returns the folder."""
    import hashlib
    import shutil

    source = PRETRAINED_DIR / name
    if not name or not (source / PRETRAINED_WEIGHTS).is_file():
        raise RunError(f"run={PRETRAINED_PREFIX}{name}: no such shipped network; available: "
                       f"{[PRETRAINED_PREFIX + n for n in pretrained_names()]}")
    expected = json.loads((source / "manifest.json").read_text())["sha256"]
    target = Path(into or PRETRAINED_RUNS) / name
    checkpoint = target / "checkpoints" / "pretrained.ckpt"
    shipped = [(source / name, target / name) for name in (CONFIG_FILE, "README.md")]
    if checkpoint.is_file() and hashlib.sha256(checkpoint.read_bytes()).hexdigest() == expected \
            and all(out.is_file() and out.read_bytes() == file.read_bytes() for file, out in shipped):
        return target  # unpacked before, and nothing in it edited since
    data = (source / PRETRAINED_WEIGHTS).read_bytes()
    if hashlib.sha256(data).hexdigest() != expected:
        raise RunError(f"{str(source / PRETRAINED_WEIGHTS)!r} does not match its manifest's SHA-256: the package is "
                       "damaged; reinstall it")
    checkpoint.parent.mkdir(parents=True, exist_ok=True)
    for file, out in shipped:  # (re)written: an edited config.yaml in the unpacked copy is replaced by the shipped one
        shutil.copyfile(file, out.with_name(f".{out.name}.partial"))
        os.replace(out.with_name(f".{out.name}.partial"), out)
    partial = checkpoint.with_name(".pretrained.ckpt.partial")
    partial.write_bytes(data)
    os.replace(partial, checkpoint)
    return target


def pack_pretrained(run_dir: str | Path, which: str, name: str, dest: Path | None = None) -> Path:
    """Ship a run's network: ``<dest>/<name>/`` (default ``posenet_lab/pretrained``) with the run's ``config.yaml``,
    ``weights.pt`` (the network's weights only, no optimizer state; loads with ``weights_only=True``) and
    ``manifest.json`` (its SHA-256, the source run and checkpoint, the run's final metrics). The README beside them
    (how it was trained, what it scores) is written by hand."""
    import hashlib
    import io

    run_dir = Path(run_dir)
    source = find_checkpoint(run_dir, which)
    checkpoint = load_checkpoint(source)
    weights = {"state_dict": {k: v for k, v in checkpoint["state_dict"].items() if k.startswith("net.")}}
    if "sigma_calibration" in checkpoint:
        weights["sigma_calibration"] = checkpoint["sigma_calibration"]
    buffer = io.BytesIO()
    torch.save(weights, buffer)
    data = buffer.getvalue()
    out = Path(dest or PRETRAINED_DIR) / name
    out.mkdir(parents=True, exist_ok=True)
    (out / PRETRAINED_WEIGHTS).write_bytes(data)
    config = run_config(run_dir)
    OmegaConf.save(config, out / CONFIG_FILE)
    metrics = Run(run_dir).metrics()
    manifest = {"name": name, "sha256": hashlib.sha256(data).hexdigest(), "source_run": str(run_dir),
                "source_checkpoint": str(source), "model": config.model.get("name"),
                "metrics": {k: v for k, v in metrics.get("metrics", {}).items()  # the training's sigma was raw
                            if k.startswith(("val/", "test/")) and "sigma" not in k},
                "sigma_calibration": checkpoint.get("sigma_calibration")}
    (out / "manifest.json").write_text(json.dumps(manifest, indent=2) + "\n")
    return out


def config_path(run_dir: str | Path) -> Path | None:
    """The run's config file (``config.yaml``, or ``.hydra/config.yaml`` for runs of older versions)."""
    for candidate in (Path(run_dir) / CONFIG_FILE, Path(run_dir) / HYDRA_CONFIG):
        if candidate.is_file():
            return candidate
    return None


def is_run(path: str | Path) -> bool:
    return config_path(path) is not None


def write_config(run_dir: str | Path, cfg: DictConfig) -> Path:
    """Write the resolved ``cfg`` (without Hydra's own node) as ``RUN_DIR/config.yaml``."""
    container = OmegaConf.to_container(cfg, resolve=True)
    container.pop("hydra", None)
    path = Path(run_dir) / CONFIG_FILE
    path.parent.mkdir(parents=True, exist_ok=True)
    OmegaConf.save(OmegaConf.create(container), path)
    return path


def run_config(run_dir: str | Path) -> DictConfig:
    """The run's own config, never the current defaults."""
    path = config_path(run_dir)
    if path is None:
        raise RunError(f"{str(Path(run_dir) / CONFIG_FILE)!r} not found: {str(run_dir)!r} is not a training run "
                       "folder")
    try:
        config = OmegaConf.load(path)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f"{path}, line {mark.line + 1}" if mark is not None else str(path)
        raise RunError(f"{where}: the run's config is not valid YAML ({getattr(error, 'problem', None) or error})") \
            from None
    if not isinstance(config, DictConfig):
        raise RunError(f"{path}: the run's config is not a mapping of settings")
    check_targets(config, path)
    return config


# What a run's config may build when it is read back (``hydra.utils.instantiate``: a config is code): the network
# and the loss, from this project's packages, and from the modules named in POSENET_TRUSTED_TARGETS (comma-separated
# prefixes, e.g. "mylab.losses.,mylab.nets.") for classes of one's own (docs/extending.md).
TRUSTED_TARGETS = {"model": "posenet_lab.models.", "loss": "posenet_lab.losses."}
TRUSTED_TARGETS_ENV = "POSENET_TRUSTED_TARGETS"


def check_targets(config: DictConfig, path: Path) -> None:
    """Refuse a run config whose ``model`` or ``loss`` names a ``_target_`` outside this project's networks and
    losses (e.g. ``pathlib.Path.write_text``), before anything is imported or built from it.

    Raises:
        RunError: naming the file, the setting and the target.
    """
    extra = tuple(p.strip() for p in os.environ.get(TRUSTED_TARGETS_ENV, "").split(",") if p.strip())

    def walk(node, where: str, prefix: str):
        if isinstance(node, dict):
            target = node.get("_target_")
            if target is not None and not str(target).startswith((prefix, *extra)):
                raise RunError(f"{path}: {where}._target_={target!r} is not one of this project's "
                               f"{prefix}* classes; a run's config is code, and only those are built from it "
                               f"(trust a module of your own with {TRUSTED_TARGETS_ENV}=<its prefix>)")
            for key, value in node.items():
                walk(value, f"{where}.{key}", prefix)
        elif isinstance(node, list):
            for k, value in enumerate(node):
                walk(value, f"{where}[{k}]", prefix)

    for group, prefix in TRUSTED_TARGETS.items():
        if group in config:
            walk(OmegaConf.to_container(config[group], resolve=False), group, prefix)


def loss_name(loss_cfg: DictConfig) -> str:
    """The short name of a run's loss (``supervised``, ``photometric``...), for reports."""
    if loss_cfg.get("name"):  # configs of runs before losses were objects
        return str(loss_cfg.name)
    cls = get_class(loss_cfg._target_)
    if hasattr(cls, "name_of"):  # a class with several forms names each (photometric, photometric_paper)
        return str(cls.name_of(loss_cfg))
    return str(getattr(cls, "name", loss_cfg._target_.rsplit(".", 1)[-1]))


def find_checkpoint(run_dir: str | Path, which: str = "best") -> Path:
    """``best`` (the checkpoint callback's choice), ``last``, ``calibrated`` (written by ``posenet_lab.calibrate``),
    or a path."""
    run_dir = Path(run_dir)
    if which == "calibrated":
        path = run_dir / "checkpoints" / CALIBRATED_CHECKPOINT
        if not path.exists():
            raise RunError(f"ckpt=calibrated: {str(path)!r} does not exist; write it with "
                           f"python -m posenet_lab.calibrate run={run_dir}")
        return path
    if which not in ("best", "last"):
        path = Path(which)
        if not path.exists():
            raise RunError(f"checkpoint {str(path)!r} does not exist")
        return path
    folder = run_dir / "checkpoints"
    last = folder / "last.ckpt"
    if which == "best":
        best = sorted(p for p in folder.glob("*.ckpt") if p.name not in ("last.ckpt", CALIBRATED_CHECKPOINT))
        if best:
            return best[-1]
    if last.exists():
        return last
    raise RunError(f"no checkpoint in {str(folder)!r}: the run has not finished an epoch")


def load_checkpoint(path: str | Path) -> dict:
    """``torch.load(weights_only=True)``; a file that is not a checkpoint gives an error naming it."""
    try:
        checkpoint = torch.load(str(path), map_location="cpu", weights_only=True)
    except Exception as error:  # noqa: BLE001 - torch raises several types for truncated or foreign files
        raise RunError(f"checkpoint {str(path)!r} cannot be read ({type(error).__name__}: {error})") from None
    if not isinstance(checkpoint, dict) or "state_dict" not in checkpoint:
        raise RunError(f"{str(path)!r} is not a Lightning checkpoint (no state_dict)")
    return checkpoint


def network_state(checkpoint: dict) -> dict:
    """The network's weights inside a LightningModule checkpoint (keys ``net.*``)."""
    return {k[len("net."):]: v for k, v in checkpoint["state_dict"].items() if k.startswith("net.")}


def check_checkpoint_fits(net: nn.Module, checkpoint: dict, path: str | Path, model_name: str | None) -> None:
    """Raise :class:`RunError` naming both models when ``checkpoint``'s network weights do not fit ``net``.

    The checkpoint's model is named from its run folder's config (``<run>/checkpoints/<file>``) when it has one.
    """
    state, own = network_state(checkpoint), net.state_dict()
    optional = {f"{name}.{key}".lstrip(".") for name, module in net.named_modules()
                for key in getattr(module, "optional_state", ())}  # filled in by the module when absent
    missing = [k for k in own if k not in state and k not in optional]
    unexpected = [k for k in state if k not in own]
    wrong = [f"{k} {tuple(state[k].shape)} for {tuple(v.shape)}" for k, v in own.items()
             if k in state and tuple(state[k].shape) != tuple(v.shape)]
    if not (missing or unexpected or wrong):
        return
    try:
        theirs = run_config(Path(path).resolve().parents[1]).model.get("name")
    except (RunError, IndexError):
        theirs = None
    details = "; ".join(filter(None, [
        f"{len(wrong)} weight(s) of another shape (first: {wrong[0]})" if wrong else "",
        f"{len(missing)} missing (first: {missing[0]})" if missing else "",
        f"{len(unexpected)} unexpected (first: {unexpected[0]})" if unexpected else ""]))
    made_by = f"model {theirs!r}" if theirs else "another model (its run's config is not beside it)"
    raise RunError(f"checkpoint {str(path)!r} was made by {made_by}, not by model {model_name!r}: {details}")


def load_network(run_dir: str | Path, which: str = "best") -> tuple[nn.Module, Path]:
    """The run's network with the weights of its ``which`` checkpoint, in eval mode."""
    cfg = run_config(run_dir)
    net = instantiate(cfg.model)
    path = find_checkpoint(run_dir, which)
    checkpoint = load_checkpoint(path)
    check_checkpoint_fits(net, checkpoint, path, cfg.model.get("name"))
    try:
        net.load_state_dict(network_state(checkpoint))
    except RuntimeError as error:
        if isinstance(error, RunError):
            raise
        raise RunError(f"checkpoint {str(path)!r} does not fit the run's model "
                       f"{cfg.model.get('name')}: {error}") from None
    return net.eval(), path


@dataclass(frozen=True)
class Run:
    """A run folder and the places inside it (see the module's docstring)."""

    path: Path

    def __post_init__(self) -> None:
        object.__setattr__(self, "path", Path(self.path))

    @property
    def config(self) -> DictConfig:
        return run_config(self.path)

    @property
    def checkpoints(self) -> Path:
        return self.path / "checkpoints"

    @property
    def export_dir(self) -> Path:
        return self.path / "export"

    @property
    def tensorboard_dir(self) -> Path:
        return self.path / "tensorboard"

    def eval_dir(self, data_name: str) -> Path:
        return self.path / "eval" / data_name

    def checkpoint(self, which: str = "best") -> Path:
        return find_checkpoint(self.path, which)

    def network(self, which: str = "best") -> tuple[nn.Module, Path]:
        return load_network(self.path, which)

    def metrics(self, skipped: list[str] | None = None) -> dict:
        """``metrics.json`` (``{}`` where there is none; ``skipped``: as :func:`read_json`)."""
        path = self.path / "metrics.json"
        return (read_json(path, skipped) or {}) if path.exists() else {}

    def evaluations(self, skipped: list[str] | None = None) -> dict[str, dict]:
        """Every evaluation's ``eval/<data set>/metrics.json`` by data set (``skipped``: as :func:`read_json`)."""
        read = {p.parent.name: read_json(p, skipped) for p in sorted((self.path / "eval").glob("*/metrics.json"))}
        return {name: data for name, data in read.items() if data is not None}

    def flights(self, skipped: list[str] | None = None) -> list[dict]:
        """Every ``python -m posenet_lab.fly`` result of the run (``fly/<sequence>/<variant>/metrics.json``;
        ``skipped``: as :func:`read_json`)."""
        read = [read_json(p, skipped) for p in sorted((self.path / "fly").glob("*/*/metrics.json"))]
        return [data for data in read if data is not None]


def read_json(path: Path, skipped: list[str] | None = None) -> dict | None:
    """The JSON object in ``path``. One that is not valid JSON (a file cut short) raises :class:`RunError` naming
    it, or, given a ``skipped`` list, is left out (``None``) with a note naming it appended there."""
    try:
        data = json.loads(Path(path).read_text())
        problem = None if isinstance(data, dict) else f"expected a JSON object, got {type(data).__name__}"
    except ValueError as error:  # a JSONDecodeError, or a UnicodeDecodeError
        problem = f"not valid JSON, cut short or damaged ({error})"
    if problem is None:
        return data
    if skipped is None:
        raise RunError(f"{path}: {problem}")
    skipped.append(f"skipped {path}: {problem}")
    return None


def find_runs(paths: list[Path]) -> list[Path]:
    """Run folders at or directly below each path (a sweep's job folders, in job order)."""
    runs = []
    for path in map(Path, paths):
        if not path.exists():
            raise RunError(f"{str(path)!r} does not exist")
        if is_run(path):
            runs.append(path)
        else:
            jobs = sorted((p for p in path.iterdir() if is_run(p)), key=lambda p: (len(p.name), p.name))
            if not jobs:
                raise RunError(f"{str(path)!r} is neither a training run nor a sweep of runs")
            runs += jobs
    return runs


# ----------------------------------------------------------------------------------------------------------------
# Export

IO_INPUTS = {
    "img1": "(B, 1, H, W) float32 in [0, 1]: the first grayscale image",
    "img2": "(B, 1, H, W) float32 in [0, 1]: the second image",
    "pose": "(B, 8) float32 homo8 [roll1, pitch1, roll_rel, pitch_rel, yaw_rel, tx, ty, tz]: camera 1's tilt "
    "(IMU), the Z-Y-X Euler angles of cam2_R_cam1 (IMU), the initial translation guess (zeros or a prior)",
}
IO_OUTPUTS = {
    "t": "(B, 3) float32: distance-scaled translation from camera 2 to camera 1 in camera 2's frame",
    "tilt": "(B, 2) float32: camera 1's roll and pitch (rad)",
    "sigma": "(B, 3) float32: the predicted standard deviation of each axis of t (the uncertainty head's; a "
             "filter's measurement variance is sigma^2)",
}
CONVENTIONS = "docs/conventions.md: world x north, y east, z down; camera z the optical axis"


def file_sha256(path: Path) -> str:
    """The SHA-256 of a file's bytes (hex)."""
    digest = hashlib.sha256()
    with open(path, "rb") as file:
        for block in iter(lambda: file.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def export_network(net: nn.Module, out_dir: str | Path, checkpoint: Path | None = None) -> dict:
    """Write ``model.onnx`` (verified with ONNX Runtime), ``model.pt2`` and ``model.torchscript.pt`` with a
    ``README.md`` and ``io.json`` describing the inputs and outputs; returns what was written and the check."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    net = net.eval().cpu()
    program = export_program(net, out_dir / "model.pt2")
    onnx_path = export_onnx(net, out_dir / "model.onnx", program=program)
    traced = export_torchscript(net, out_dir / "model.torchscript.pt")
    differences = max_difference(net, {"onnx": onnx_session(onnx_path), "torch_export": program,
                                       "torchscript": traced})
    if differences["onnx"] > ONNX_TOLERANCE:
        raise RunError(f"ONNX Runtime differs from eager by {differences['onnx']:.2e} > {ONNX_TOLERANCE}")
    height, width = net.image_hw
    outputs = {name: IO_OUTPUTS.get(name, "see the model's documentation") for name in net.output_names}
    io = {"inputs": dict(IO_INPUTS), "outputs": outputs, "conventions": CONVENTIONS,
          "model": getattr(net, "name", type(net).__name__), "image_size": [height, width], "batch": "dynamic",
          "checkpoint": str(checkpoint) if checkpoint else None, "max_abs_difference_to_eager": differences,
          "files": ["model.onnx", "model.pt2", "model.torchscript.pt"],
          "sha256": {name: file_sha256(out_dir / name) for name in ("model.onnx", "model.pt2", "model.torchscript.pt")}}
    head = getattr(net, "scale_head", None)
    if head is not None:
        io["sigma_calibrated"] = bool(head.calibrated)  # by posenet_lab.calibrate (the checkpoint's calibration.json)
    (out_dir / "io.json").write_text(json.dumps(io, indent=2) + "\n")
    signature = ", ".join(f"{name} {text.split(' float32')[0]}" for name, text in outputs.items())
    (out_dir / "README.md").write_text(
        f"# {io['model']}: exported network\n\n"
        f"`img1 (B,1,{height},{width}), img2 (B,1,{height},{width}), pose (B,8) -> {signature}`, batch dynamic.\n\n"
        f"- `img1`, `img2`: grayscale in [0, 1].\n"
        f"- `pose`: {IO_INPUTS['pose']}.\n"
        + "".join(f"- `{name}`: {text}.\n" for name, text in outputs.items())
        + f"- Conventions: {CONVENTIONS}.\n\n"
        "Files: `model.onnx` (ONNX, opset 18; `onnxruntime.InferenceSession`), `model.pt2` (`torch.export.load`), "
        "`model.torchscript.pt` (`torch.jit.load`, LibTorch `torch::jit::load`).\n"
        f"Largest difference to the eager model on a check batch: {differences}.\n"
    )
    return io


__all__ = [
    "CONFIG_FILE",
    "Run",
    "RunError",
    "config_path",
    "export_network",
    "find_checkpoint",
    "find_runs",
    "is_run",
    "load_checkpoint",
    "load_network",
    "loss_name",
    "materialise_pretrained",
    "network_state",
    "pack_pretrained",
    "pretrained_names",
    "read_json",
    "resolve_run",
    "run_config",
    "write_config",
]
