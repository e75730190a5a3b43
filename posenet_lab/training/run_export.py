"""Rebuilding a run's network from its own saved config and exporting its best checkpoint."""

from __future__ import annotations

import json
from pathlib import Path

import torch
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf
from torch import nn

from posenet_lab.models.export import (
    export_onnx,
    export_program,
    export_torchscript,
    max_difference,
    onnx_session,
)

ONNX_TOLERANCE = 1e-4


class RunError(RuntimeError):
    """A run folder without what is needed (config, checkpoint) or with a corrupt checkpoint."""


def run_config(run_dir: str | Path) -> DictConfig:
    """The run's own composed config (``RUN_DIR/.hydra/config.yaml``), never the current defaults."""
    path = Path(run_dir) / ".hydra" / "config.yaml"
    if not path.exists():
        raise RunError(f"{str(path)!r} not found: {str(run_dir)!r} is not a training run folder")
    return OmegaConf.load(path)


def find_checkpoint(run_dir: str | Path, which: str = "best") -> Path:
    """``best`` (the checkpoint callback's choice), ``last``, or a path."""
    run_dir = Path(run_dir)
    if which not in ("best", "last"):
        path = Path(which)
        if not path.exists():
            raise RunError(f"checkpoint {str(path)!r} does not exist")
        return path
    folder = run_dir / "checkpoints"
    last = folder / "last.ckpt"
    if which == "best":
        best = sorted(p for p in folder.glob("*.ckpt") if p.name != "last.ckpt")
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


def load_network(run_dir: str | Path, which: str = "best") -> tuple[nn.Module, Path]:
    """The run's network with the weights of its ``which`` checkpoint, in eval mode."""
    cfg = run_config(run_dir)
    net = instantiate(cfg.model)
    path = find_checkpoint(run_dir, which)
    try:
        net.load_state_dict(network_state(load_checkpoint(path)))
    except RuntimeError as error:
        if isinstance(error, RunError):
            raise
        raise RunError(f"checkpoint {str(path)!r} does not fit the run's model {cfg.model.get('name')}: {error}") from None
    return net.eval(), path


IO_DESCRIPTION = {
    "inputs": {
        "img1": "(B, 1, H, W) float32 in [0, 1]: the first grayscale image",
        "img2": "(B, 1, H, W) float32 in [0, 1]: the second image",
        "pose": "(B, 8) float32 homo8 [roll1, pitch1, roll_rel, pitch_rel, yaw_rel, tx, ty, tz]: camera 1's tilt "
        "(IMU), the Z-Y-X Euler angles of cam2_R_cam1 (IMU), the initial translation guess (zeros or a prior)",
    },
    "conventions": "shared/spec/CONVENTIONS.md: world x north, y east, z down; camera z the optical axis",
}


def export_network(net: nn.Module, out_dir: str | Path, checkpoint: Path | None = None) -> dict:
    """Write ``model.onnx`` (verified with ONNX Runtime), ``model.pt2`` and ``model.torchscript.pt`` with a
    ``README.md`` and ``io.json`` describing the inputs; returns what was written and the check's result."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    net = net.eval().cpu()
    onnx_path = export_onnx(net, out_dir / "model.onnx")
    program = export_program(net, out_dir / "model.pt2")
    traced = export_torchscript(net, out_dir / "model.torchscript.pt")
    differences = max_difference(net, {"onnx": onnx_session(onnx_path), "torch_export": program,
                                       "torchscript": traced})
    if differences["onnx"] > ONNX_TOLERANCE:
        raise RunError(f"ONNX Runtime differs from eager by {differences['onnx']:.2e} > {ONNX_TOLERANCE}")
    output = net.output_names[0]
    height, width = net.image_hw
    io = dict(IO_DESCRIPTION)
    io["outputs"] = {
        "t": "(B, 3) float32: distance-scaled translation from camera 2 to camera 1 in camera 2's frame",
        "tilt": "(B, 2) float32: camera 1's roll and pitch (rad)",
    }[output]
    io.update(model=getattr(net, "name", type(net).__name__), image_size=[height, width], batch="dynamic",
              checkpoint=str(checkpoint) if checkpoint else None, max_abs_difference_to_eager=differences,
              files=["model.onnx", "model.pt2", "model.torchscript.pt"])
    (out_dir / "io.json").write_text(json.dumps(io, indent=2) + "\n")
    (out_dir / "README.md").write_text(
        f"# {io['model']}: exported network\n\n"
        f"`img1 (B,1,{height},{width}), img2 (B,1,{height},{width}), pose (B,8) -> {output} ({io['outputs']})`, "
        "batch dynamic.\n\n"
        f"- `img1`, `img2`: {IO_DESCRIPTION['inputs']['img1'].split(': ')[0]} grayscale in [0, 1].\n"
        f"- `pose`: {IO_DESCRIPTION['inputs']['pose']}.\n"
        f"- Conventions: {IO_DESCRIPTION['conventions']}.\n\n"
        "Files: `model.onnx` (ONNX, opset 18; `onnxruntime.InferenceSession`), `model.pt2` (`torch.export.load`), "
        "`model.torchscript.pt` (`torch.jit.load`, LibTorch `torch::jit::load`).\n"
        f"Largest difference to the eager model on a check batch: {differences}.\n"
    )
    return io
