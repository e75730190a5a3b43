"""The trained network as a method, in each backend (``backend=``): ``torch`` (eager), ``torchscript``,
``onnx`` (ONNX Runtime), ``torch_export`` (a ``torch.export`` program) and ``inductor`` (``torch.compile``).

A backend turns the network into ``(img1, img2, pose) -> [t (B, 3), sigma (B, 3)?]`` numpy arrays (every output
of the network, in the order of ``net.output_names``). The file-based backends (``torchscript``, ``onnx``: what a
flight computer runs) use the run's own ``export/`` file when its ``io.json`` says it was made from the chosen
checkpoint, and export into the work folder otherwise.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from posenet_lab.geometry import Intrinsics
from posenet_lab.registry import Registry

from .base import METHODS, Estimate, MethodError, MethodSettings, Pair

Runner = Callable[[torch.Tensor, torch.Tensor, torch.Tensor], list[np.ndarray]]

BACKENDS: Registry[Callable[..., Runner]] = Registry("backend", setting="backend")
"""Name -> ``(net, checkpoint, run, workdir) -> Runner``."""

EXPORTED_FILES = {"torchscript": "model.torchscript.pt", "onnx": "model.onnx"}


def exported_file(net, checkpoint: Path, run: Path, backend: str, workdir: Path) -> Path:
    """The run's ``export/`` file of ``backend`` when it was made from ``checkpoint``, else a fresh export into
    ``workdir``."""
    from posenet_lab.models import export as exporting

    path = run / "export" / EXPORTED_FILES[backend]
    io_file = run / "export" / "io.json"
    exported_from = json.loads(io_file.read_text()).get("checkpoint") if io_file.is_file() else None
    if path.is_file() and exported_from and Path(exported_from).resolve() == Path(checkpoint).resolve():
        return path
    workdir.mkdir(parents=True, exist_ok=True)
    path = workdir / EXPORTED_FILES[backend]
    (exporting.export_torchscript if backend == "torchscript" else exporting.export_onnx)(net, path)
    return path


@BACKENDS.register("torch")
def torch_backend(net, checkpoint: Path, run: Path, workdir: Path) -> tuple[Runner, str]:
    """Eager PyTorch."""
    from posenet_lab.models.export import as_arrays

    def run_eager(img1, img2, pose):
        with torch.inference_mode():
            return as_arrays(net(img1, img2, pose))
    return run_eager, "eager"


@BACKENDS.register("torchscript")
def torchscript_backend(net, checkpoint: Path, run: Path, workdir: Path) -> tuple[Runner, str]:
    """The TorchScript file, as LibTorch runs it on a flight computer (the paper's deployment)."""
    from posenet_lab.models.export import as_arrays

    path = exported_file(net, checkpoint, run, "torchscript", workdir)
    module = torch.jit.load(str(path)).eval()

    def run_torchscript(img1, img2, pose):
        with torch.inference_mode():
            return as_arrays(module(img1, img2, pose))
    return run_torchscript, str(path)


@BACKENDS.register("onnx")
def onnx_backend(net, checkpoint: Path, run: Path, workdir: Path) -> tuple[Runner, str]:
    """The ONNX file run by ONNX Runtime (CPU)."""
    from posenet_lab.models.export import onnx_session, run_onnx_all

    path = exported_file(net, checkpoint, run, "onnx", workdir)
    session = onnx_session(path)
    return (lambda img1, img2, pose: run_onnx_all(session, img1, img2, pose)), str(path)


@BACKENDS.register("torch_export")
def torch_export_backend(net, checkpoint: Path, run: Path, workdir: Path) -> tuple[Runner, str]:
    """A ``torch.export`` program of the network."""
    from posenet_lab.models.export import as_arrays, export_program

    workdir.mkdir(parents=True, exist_ok=True)
    program = export_program(net, workdir / "model.pt2").module()

    def run_program(img1, img2, pose):
        with torch.no_grad():
            return as_arrays(program(img1, img2, pose))
    return run_program, str(workdir / "model.pt2")


@BACKENDS.register("inductor")
def inductor_backend(net, checkpoint: Path, run: Path, workdir: Path) -> tuple[Runner, str]:
    """Compiled by ``torch.compile``'s inductor with the weights frozen in (C++ between the kernels on a CPU, which
    needs a C++ compiler); each batch size compiles once, on its first call."""
    from posenet_lab.models.export import as_arrays, compile_for_inference

    compiled = compile_for_inference(net)
    return (lambda img1, img2, pose: as_arrays(compiled(img1, img2, pose))), "inductor"


def load_translation_network(run: Path | None, ckpt: str):
    """The run's network and checkpoint path, checked to be one that refines a translation prior (output ``t``)."""
    from posenet_lab.runs import load_network

    if run is None:
        raise MethodError("the method network needs run=RUN_DIR (a trained network)")
    net, checkpoint = load_network(run, ckpt)
    outputs = tuple(getattr(net, "output_names", ()))
    if "t" not in outputs:
        raise MethodError(f"run={str(run)!r}: its model {getattr(net, 'name', type(net).__name__)!r} predicts "
                          f"{list(outputs)}, not a translation t refined from a prior pose; the methods need a "
                          "translation network (the PoseNet family, e.g. model=table2_row6)")
    return net, checkpoint


def network_camera(net) -> Intrinsics:
    """The pinhole camera the network was built for (its ``K`` and image size)."""
    K = net.K.double()
    return Intrinsics(fx=float(K[0, 0]), fy=float(K[1, 1]), cx=float(K[0, 2]), cy=float(K[1, 2]),
                      width=int(net.image_hw[1]), height=int(net.image_hw[0]))


class NetworkMethod:
    """A trained run's network in one backend. ``t`` is the network's, ``sigma`` its uncertainty head's (``None``
    without one), ``ok`` where ``t`` is finite.

    Example:
        ``NetworkMethod(MethodSettings(run=Path("outputs/runs/pretrained/cpu_reference"), backend="onnx"))``
    """

    name = "network"

    def __init__(self, settings: MethodSettings) -> None:
        self.net, self.checkpoint = load_translation_network(settings.run, settings.ckpt)
        self.run, self.runs_from = BACKENDS.get(settings.backend)(self.net, self.checkpoint, settings.run,
                                                                  settings.workdir)
        self.camera = network_camera(self.net)
        self.output_names = tuple(self.net.output_names)
        self.provenance = {"run": str(settings.run), "checkpoint": str(self.checkpoint),
                           "backend": settings.backend, "runs_from": self.runs_from}

    def estimate(self, pair: Pair, pose: torch.Tensor) -> Estimate:
        outputs = self.run(pair.img1, pair.img2, pose.float())
        t = np.asarray(outputs[0])
        sigma = np.asarray(outputs[1]) if "sigma" in self.output_names and len(outputs) > 1 else None
        return Estimate(t, sigma, np.isfinite(t).all(axis=-1))


METHODS.add("network", NetworkMethod)

__all__ = ["BACKENDS", "EXPORTED_FILES", "NetworkMethod", "load_translation_network", "network_camera"]
