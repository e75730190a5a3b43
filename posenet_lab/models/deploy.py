"""Deployable forms of a network: ONNX (verified with ONNX Runtime), ``torch.export`` programs, TorchScript traces.

Every form has the I/O ``img1 (B, 1, H, W), img2 (B, 1, H, W), pose (B, 8) -> t (B, 3)`` (``tilt (B, 2)`` for a
:class:`~posenet_lab.models.TiltNet`; ``t (B, 3), sigma (B, 3)`` for a network with an uncertainty head, in the order
of ``model.output_names``) with a dynamic batch ``B``.
"""

from __future__ import annotations

import contextlib
import logging
import warnings
from pathlib import Path

import numpy as np
import torch
from torch import Tensor, nn

from posenet_lab.geometry import make_homo8

INPUT_NAMES = ("img1", "img2", "pose")
ONNX_OPSET = 18
# The ONNX exporter's graph passes log every step at INFO (a hundred lines per export under Hydra's logging).
EXPORTER_LOGGERS = ("onnx_ir", "onnxscript")


@contextlib.contextmanager
def _quiet_exporter_logs():
    """The exporter's own loggers at WARNING for the duration; their levels as they were afterwards."""
    loggers = [logging.getLogger(name) for name in EXPORTER_LOGGERS]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.setLevel(max(logger.getEffectiveLevel(), logging.WARNING))
    try:
        yield
    finally:
        for logger, level in zip(loggers, levels):
            logger.setLevel(level)


def example_inputs(model: nn.Module, batch: int = 2, seed: int = 0) -> tuple[Tensor, Tensor, Tensor]:
    """Random images in [0, 1] and a plausible homo8 (tilts and rotations of a few degrees, zero translation)."""
    generator = torch.Generator().manual_seed(seed)
    height, width = model.image_hw
    img1 = torch.rand(batch, 1, height, width, generator=generator)
    img2 = torch.rand(batch, 1, height, width, generator=generator)
    attitude = (torch.rand(batch, 5, generator=generator) - 0.5) * 0.3
    return img1, img2, make_homo8(attitude[:, :2], attitude[:, 2:])


def _dynamic_batch() -> dict:
    batch = torch.export.Dim("batch", min=1, max=4096)
    return {"img1": {0: batch}, "img2": {0: batch}, "pose": {0: batch}}


def export_program(model: nn.Module, path: str | Path) -> torch.export.ExportedProgram:
    """``torch.export`` the model with a dynamic batch and save the program (``.pt2``)."""
    model = model.eval()
    program = torch.export.export(model, example_inputs(model), dynamic_shapes=_dynamic_batch())
    torch.export.save(program, str(path))
    return program


def export_onnx(model: nn.Module, path: str | Path, opset: int = ONNX_OPSET,
                program: torch.export.ExportedProgram | None = None) -> Path:
    """Export to ONNX (``GridSample`` needs opset >= 16) with a dynamic batch; returns the path.

    ``program``: ``model`` already ``torch.export``-ed (:func:`export_program`), translated instead of tracing the
    model again (the same graph, inputs and outputs; for table1_row8 on 2 cores the ONNX step took 4.7 s after a
    2.2 s ``torch.export`` instead of 12.1 s on its own).
    """
    model = model.eval()
    with warnings.catch_warnings(), _quiet_exporter_logs():
        warnings.simplefilter("ignore")
        onnx_program = torch.onnx.export(
            model if program is None else program,
            example_inputs(model),
            dynamo=True,
            input_names=list(INPUT_NAMES),
            output_names=list(model.output_names),
            dynamic_shapes=_dynamic_batch(),
            opset_version=opset,
            verbose=False,
        )
    onnx_program.save(str(path))
    return Path(path)


def export_torchscript(model: nn.Module, path: str | Path) -> torch.jit.ScriptModule:
    """A TorchScript trace for LibTorch users (as the paper deployed its networks); the batch stays dynamic."""
    model = model.eval()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        traced = torch.jit.trace(model, example_inputs(model), check_trace=False)
    traced.save(str(path))
    return traced


def compile_for_inference(model: nn.Module):
    """``model`` through ``torch.compile``'s inductor, for inference: ``(img1, img2, pose) -> outputs``, without
    gradients, the same values as eager to float32's rounding.

    The weights are frozen into the compiled graph as constants (inductor's ``freezing``), which on a CPU lets it
    prepack the convolutions' weights for oneDNN once and fuse each with its ReLU; on a CPU the code between the
    kernels is C++ (``cpp_wrapper``) instead of Python, which is a good part of a batch-1 call. Both settings apply
    only while this function's calls run. Shapes are static: each new batch size compiles once (20-45 s on a
    2-core CPU, which needs a C++ compiler), and the weights are those at that first call: a network trained further
    must be compiled again. ``python -m benchmarks.models`` times it beside eager, ONNX Runtime and the exports.
    """
    import torch._inductor.config as inductor_config

    model = model.eval()
    on_cpu = all(t.device.type == "cpu" for t in [*model.parameters(), *model.buffers()])
    settings = {"freezing": True, "cpp_wrapper": on_cpu}
    compiled = torch.compile(model, dynamic=False)

    def run(img1: Tensor, img2: Tensor, pose: Tensor):
        with torch.no_grad(), inductor_config.patch(settings):
            return compiled(img1, img2, pose)
    return run


def onnx_session(path: str | Path, threads: int | None = None):
    """An ONNX Runtime CPU session for an exported file."""
    import onnxruntime as ort

    options = ort.SessionOptions()
    if threads is not None:
        options.intra_op_num_threads = threads
    return ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])


def run_onnx_all(session, img1: Tensor, img2: Tensor, pose: Tensor) -> list[np.ndarray]:
    """Every output of the exported network, in the order of its ``output_names``."""
    feeds = {name: x.detach().cpu().numpy().astype(np.float32) for name, x in zip(INPUT_NAMES, (img1, img2, pose))}
    return session.run(None, feeds)


def run_onnx(session, img1: Tensor, img2: Tensor, pose: Tensor) -> np.ndarray:
    """The first output (``t`` for translation networks)."""
    return run_onnx_all(session, img1, img2, pose)[0]


def as_arrays(output) -> list[np.ndarray]:
    """A network's output (one tensor, or a tuple of them) as a list of numpy arrays."""
    if isinstance(output, (tuple, list)):
        return [o.detach().cpu().numpy() if isinstance(o, Tensor) else np.asarray(o) for o in output]
    return [output.detach().cpu().numpy() if isinstance(output, Tensor) else np.asarray(output)]


def max_difference(model: nn.Module, forms: dict[str, object], batch: int = 3, seed: int = 1) -> dict[str, float]:
    """Largest absolute difference between the eager model and each exported form on a fresh batch.

    ``forms`` maps a name to an ONNX Runtime session, an ``ExportedProgram`` or a TorchScript module.
    """
    inputs = example_inputs(model, batch=batch, seed=seed)
    with torch.no_grad():
        reference = as_arrays(model.eval()(*inputs))
        differences = {}
        for name, form in forms.items():
            if isinstance(form, torch.export.ExportedProgram):
                outputs = as_arrays(form.module()(*inputs))
            elif isinstance(form, torch.jit.ScriptModule):
                outputs = as_arrays(form(*inputs))
            else:
                outputs = run_onnx_all(form, *inputs)
            shapes, expected = [o.shape for o in outputs], [r.shape for r in reference]
            if shapes != expected:
                raise AssertionError(f"{name}: output shapes {shapes} differ from eager {expected}")
            differences[name] = max(float(np.abs(o - r).max()) for o, r in zip(outputs, reference))
    return differences
