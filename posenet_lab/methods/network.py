"""The trained network as a method, in each backend (``backend=``): ``torch`` (eager), ``torchscript``,
``onnx`` (ONNX Runtime), ``torch_export`` (a ``torch.export`` program) and ``inductor`` (``torch.compile``).

A backend turns the network into ``(img1, img2, pose) -> [t (B, 3), sigma (B, 3)?]`` numpy arrays (every output
of the network, in the order of ``net.output_names``). The file-based backends (``torchscript``, ``onnx``: what a
flight computer runs) use the run's own ``export/`` file when its ``io.json`` says it was made from the chosen
checkpoint, and export into the work folder otherwise.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from posenet_lab.geometry import Intrinsics
from posenet_lab.registry import Registry

from .base import METHODS, Estimate, MethodError, MethodSettings, Pair

log = logging.getLogger(__name__)

Runner = Callable[[torch.Tensor, torch.Tensor, torch.Tensor], list[np.ndarray]]

BACKENDS: Registry[Callable[..., Runner]] = Registry("backend", setting="backend")
"""Name -> ``(net, checkpoint, run, workdir) -> Runner``."""

EXPORTED_FILES = {"torchscript": "model.torchscript.pt", "onnx": "model.onnx"}


def exported_file(net, checkpoint: Path, run: Path, backend: str, workdir: Path) -> Path:
    """The run's ``export/`` file of ``backend`` when it was made from ``checkpoint``, else a fresh export into
    ``workdir``.

    Args:
        net: the run's network (exported when the run's own file does not fit).
        checkpoint: the checkpoint the weights of ``net`` come from.
        run: the run folder.
        backend: ``torchscript`` or ``onnx`` (:data:`EXPORTED_FILES`).
        workdir: where a fresh export is written.

    Returns:
        the path of the file to run.

    Example:
        >>> EXPORTED_FILES["onnx"]
        'model.onnx'
        >>> path = exported_file(net, checkpoint, run, "onnx", Path("outputs/work"))  # doctest: +SKIP
    """
    from posenet_lab.models import deploy as exporting

    from posenet_lab.runs import file_sha256

    path = run / "export" / EXPORTED_FILES[backend]
    io_file = run / "export" / "io.json"
    io = json.loads(io_file.read_text()) if io_file.is_file() else {}
    exported_from = io.get("checkpoint")
    if path.is_file() and exported_from and Path(exported_from).resolve() == Path(checkpoint).resolve():
        recorded = (io.get("sha256") or {}).get(path.name)
        if recorded is not None and recorded == file_sha256(path):
            return path
        log.warning("%s is not the file io.json records for %s (%s): exporting the checkpoint afresh into %s",
                    path, checkpoint, "no hash recorded" if recorded is None else "its SHA-256 differs", workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    path = workdir / EXPORTED_FILES[backend]
    (exporting.export_torchscript if backend == "torchscript" else exporting.export_onnx)(net, path)
    return path


@BACKENDS.register("torch")
def torch_backend(net, checkpoint: Path, run: Path, workdir: Path) -> tuple[Runner, str]:
    """Eager PyTorch.

    Args:
        net: the network, ``(img1 (B, 1, H, W), img2 (B, 1, H, W), pose (B, 8)) -> t (B, 3)`` (and ``sigma``).
        checkpoint, run, workdir: not used by this backend (the file-based ones read or write there).

    Returns:
        the runner, ``(img1, img2, pose) -> [t (B, 3), sigma (B, 3)?]`` numpy arrays, and what it runs from.

    Example:
        >>> class Halve(torch.nn.Module):  # a stand-in network: half the translation prior
        ...     def forward(self, img1, img2, pose):
        ...         return pose[:, 5:] / 2
        >>> runner, runs_from = torch_backend(Halve(), Path("best.ckpt"), Path("run"), Path("work"))
        >>> images = torch.zeros(1, 1, 4, 6)
        >>> runner(images, images, torch.ones(1, 8))[0].tolist(), runs_from
        ([[0.5, 0.5, 0.5]], 'eager')
    """
    from posenet_lab.models.deploy import as_arrays

    def run_eager(img1, img2, pose):
        with torch.inference_mode():
            return as_arrays(net(img1, img2, pose))
    return run_eager, "eager"


@BACKENDS.register("torchscript")
def torchscript_backend(net, checkpoint: Path, run: Path, workdir: Path) -> tuple[Runner, str]:
    """The TorchScript file, as LibTorch runs it on a flight computer (the paper's deployment).

    Args:
        net, checkpoint, run, workdir: as :func:`exported_file` (the run's file, or an export into ``workdir``).

    Returns:
        the runner, ``(img1 (B, 1, H, W), img2 (B, 1, H, W), pose (B, 8)) -> [t (B, 3), sigma (B, 3)?]`` numpy
        arrays, and the path of the file it runs.

    Example:
        >>> BACKENDS.get("torchscript") is torchscript_backend
        True
        >>> runner, path = torchscript_backend(net, checkpoint, run, Path("outputs/work"))  # doctest: +SKIP
    """
    from posenet_lab.models.deploy import as_arrays

    path = exported_file(net, checkpoint, run, "torchscript", workdir)
    module = torch.jit.load(str(path)).eval()

    def run_torchscript(img1, img2, pose):
        with torch.inference_mode():
            return as_arrays(module(img1, img2, pose))
    return run_torchscript, str(path)


@BACKENDS.register("onnx")
def onnx_backend(net, checkpoint: Path, run: Path, workdir: Path) -> tuple[Runner, str]:
    """The ONNX file run by ONNX Runtime (CPU).

    Args:
        net, checkpoint, run, workdir: as :func:`exported_file` (the run's file, or an export into ``workdir``).

    Returns:
        the runner, ``(img1 (B, 1, H, W), img2 (B, 1, H, W), pose (B, 8)) -> [t (B, 3), sigma (B, 3)?]`` numpy
        arrays, and the path of the file it runs.

    Example:
        >>> BACKENDS.get("onnx") is onnx_backend
        True
        >>> runner, path = onnx_backend(net, checkpoint, run, Path("outputs/work"))  # doctest: +SKIP
    """
    from posenet_lab.models.deploy import onnx_session, run_onnx_all

    path = exported_file(net, checkpoint, run, "onnx", workdir)
    session = onnx_session(path)
    return (lambda img1, img2, pose: run_onnx_all(session, img1, img2, pose)), str(path)


@BACKENDS.register("torch_export")
def torch_export_backend(net, checkpoint: Path, run: Path, workdir: Path) -> tuple[Runner, str]:
    """A ``torch.export`` program of the network.

    Args:
        net: the network, exported into ``workdir / "model.pt2"``.
        checkpoint, run: not used by this backend.
        workdir: where the program is written.

    Returns:
        the runner, ``(img1 (B, 1, H, W), img2 (B, 1, H, W), pose (B, 8)) -> [t (B, 3), sigma (B, 3)?]`` numpy
        arrays, and the path of the program.

    Example:
        >>> BACKENDS.get("torch_export") is torch_export_backend
        True
        >>> runner, path = torch_export_backend(net, checkpoint, run, Path("outputs/work"))  # doctest: +SKIP
    """
    from posenet_lab.models.deploy import as_arrays, export_program

    workdir.mkdir(parents=True, exist_ok=True)
    program = export_program(net, workdir / "model.pt2").module()

    def run_program(img1, img2, pose):
        with torch.no_grad():
            return as_arrays(program(img1, img2, pose))
    return run_program, str(workdir / "model.pt2")


@BACKENDS.register("inductor")
def inductor_backend(net, checkpoint: Path, run: Path, workdir: Path) -> tuple[Runner, str]:
    """Compiled by ``torch.compile``'s inductor with the weights frozen in (C++ between the kernels on a CPU, which
    needs a C++ compiler); each batch size compiles once, on its first call.

    Args:
        net: the network.
        checkpoint, run, workdir: not used by this backend.

    Returns:
        the runner, ``(img1 (B, 1, H, W), img2 (B, 1, H, W), pose (B, 8)) -> [t (B, 3), sigma (B, 3)?]`` numpy
        arrays, and ``"inductor"``.

    Example:
        >>> BACKENDS.get("inductor") is inductor_backend
        True
        >>> runner, runs_from = inductor_backend(net, checkpoint, run, Path("outputs/work"))  # doctest: +SKIP
    """
    from posenet_lab.models.deploy import as_arrays, compile_for_inference

    compiled = compile_for_inference(net)
    return (lambda img1, img2, pose: as_arrays(compiled(img1, img2, pose))), "inductor"


def load_translation_network(run: Path | None, ckpt: str):
    """The run's network and checkpoint path, checked to be one that refines a translation prior (output ``t``).

    Args:
        run: the training run folder (``None`` fails: the network needs one).
        ckpt: ``best``, ``last``, ``calibrated`` or a checkpoint path.

    Returns:
        the network (in eval mode) and the checkpoint's path (``MethodError`` for a network without output ``t``).

    Example:
        >>> load_translation_network(None, "best")
        Traceback (most recent call last):
            ...
        posenet_lab.methods.base.MethodError: the method network needs run=RUN_DIR (a trained network)
        >>> net, checkpoint = load_translation_network(Path("outputs/runs/my_run"), "best")  # doctest: +SKIP
    """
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
    """The pinhole camera the network was built for (its ``K`` and image size).

    Args:
        net: a network with ``K (3, 3)`` and ``image_hw`` ``(H, W)``.

    Returns:
        its :class:`~posenet_lab.geometry.Intrinsics`.

    Example:
        >>> from types import SimpleNamespace
        >>> stand_in = SimpleNamespace(K=Intrinsics().matrix(), image_hw=(224, 320))
        >>> network_camera(stand_in) == Intrinsics()
        True
    """
    K = net.K.double()
    return Intrinsics(fx=float(K[0, 0]), fy=float(K[1, 1]), cx=float(K[0, 2]), cy=float(K[1, 2]),
                      width=int(net.image_hw[1]), height=int(net.image_hw[0]))


class NetworkMethod:
    """A trained run's network in one backend. ``t`` is the network's, ``sigma`` its uncertainty head's (``None``
    without one), ``ok`` where ``t`` is finite.

    Args:
        settings: ``run``, ``ckpt``, ``backend`` and ``workdir`` are used.

    Example:
        >>> NetworkMethod(MethodSettings())  # no run
        Traceback (most recent call last):
            ...
        posenet_lab.methods.base.MethodError: the method network needs run=RUN_DIR (a trained network)
        >>> settings = MethodSettings(run=Path("outputs/runs/pretrained/cpu_reference"), backend="onnx")
        >>> estimate = NetworkMethod(settings).estimate(pair, pose)  # doctest: +SKIP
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
        """The network on the float frames and ``pose (B, 8)`` (as float32).

        Returns:
            the :class:`~posenet_lab.methods.Estimate`: ``t (B, 3)``, ``sigma (B, 3)`` or ``None``, ``ok (B,)``.
        """
        outputs = self.run(pair.img1, pair.img2, pose.float())
        t = np.asarray(outputs[0])
        sigma = np.asarray(outputs[1]) if "sigma" in self.output_names and len(outputs) > 1 else None
        return Estimate(t, sigma, np.isfinite(t).all(axis=-1))


METHODS.add("network", NetworkMethod)

__all__ = ["BACKENDS", "EXPORTED_FILES", "NetworkMethod", "load_translation_network", "network_camera"]
