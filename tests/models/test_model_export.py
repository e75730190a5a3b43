"""Every model config exports to ONNX (checked with ONNX Runtime), torch.export and TorchScript, batch dynamic."""

from __future__ import annotations

import logging
import re

import numpy as np
import onnx
import pytest
import torch
from hydra.utils import instantiate

from posenet_lab.configs import compose
from posenet_lab.models.deploy import (
    EXPORTER_LOGGERS,
    ONNX_OPSET,
    compile_for_inference,
    example_inputs,
    export_onnx,
    export_program,
    export_torchscript,
    max_difference,
    onnx_session,
    run_onnx,
)
from posenet_lab.models.paper import ALIASES
from posenet_lab.summary import model_names

from ..helpers import NO_CXX

# Aliases build the same modules as their rows (test_models.py checks that), so they are not exported again.
EXPORTED = [name for name in model_names() if name not in ALIASES]
# One config per code path the exports go through runs by default (dense, residual and separable blocks, plain
# ones in image and feature pyramids, the tilt network; shared weights export the same graph); the other rows,
# about 10 s each, are `slow`
# (`make test-all`).
EVERY_PATH = {"table1_row2", "table1_row3", "icstn3_separable", "table2_row4", "table2_row6", "table4_row1"}


@pytest.mark.parametrize(
    "name", [pytest.param(n, marks=() if n in EVERY_PATH else pytest.mark.slow) for n in EXPORTED]
)
def test_exports_agree_with_eager(name, tmp_path):
    torch.manual_seed(0)
    model = instantiate(compose("train", [f"model={name}"]).model).eval()
    program = export_program(model, tmp_path / "model.pt2")
    onnx_path = export_onnx(model, tmp_path / "model.onnx", program=program)  # as export_network does
    graph = onnx.load(str(onnx_path))
    assert any(op.domain in ("", "ai.onnx") and op.version >= 17 for op in graph.opset_import)
    assert "GridSample" in {node.op_type for node in graph.graph.node}
    traced = export_torchscript(model, tmp_path / "model.torchscript.pt")
    forms = {
        "onnx": onnx_session(onnx_path),
        "torch_export": torch.export.load(str(tmp_path / "model.pt2")),
        "torchscript": torch.jit.load(str(tmp_path / "model.torchscript.pt")),
    }
    # Exported with a batch of 2; a batch of 3 and of 1 exercise the dynamic batch.
    for batch in (3, 1):
        differences = max_difference(model, forms, batch=batch, seed=batch)
        assert differences["onnx"] <= 1e-4, differences
        assert differences["torch_export"] <= 1e-5, differences
        assert differences["torchscript"] <= 1e-5, differences
    assert program is not None and traced is not None


def test_onnx_inputs_and_outputs_are_named(tmp_path, caplog):
    caplog.set_level(logging.INFO)  # as under Hydra's logging
    model = instantiate(compose("train", ["model=table1_row1"]).model).eval()  # one block: the quickest export
    traced = onnx_session(export_onnx(model, tmp_path / "m.onnx"))
    translated = onnx_session(export_onnx(model, tmp_path / "p.onnx",
                                          program=export_program(model, tmp_path / "m.pt2")))
    inputs = example_inputs(model, batch=5)
    for session in (traced, translated):  # traced from the model, or translated from its torch.export program
        assert [i.name for i in session.get_inputs()] == ["img1", "img2", "pose"]
        assert [o.name for o in session.get_outputs()] == ["t"]
        assert session.get_inputs()[0].shape == ["batch", 1, 224, 320]  # the batch stays symbolic, named
        assert session.get_outputs()[0].shape == ["batch", 3]
    out = run_onnx(traced, *inputs)
    assert out.shape == (5, 3)
    np.testing.assert_array_equal(run_onnx(translated, *inputs), out)
    # The exporter's per-pass INFO lines stay out of a run's log, and its loggers' levels are left as they were.
    assert not [r for r in caplog.records if r.name.startswith(EXPORTER_LOGGERS) and r.levelno < logging.WARNING]
    assert all(logging.getLogger(name).level == logging.NOTSET for name in EXPORTER_LOGGERS)
    assert ONNX_OPSET >= 17



@pytest.mark.skipif(NO_CXX, reason="inductor on a CPU needs a C++ compiler")
def test_compiled_for_inference_agrees_with_eager_with_the_weights_frozen_in():
    """evaluate's and fly's ``backend=inductor``: the feature-pyramid cascade (its feature warps and the full-size
    derotation) compiled with inductor's freezing gives eager's translation to float32's rounding; the generated
    code runs the convolutions as prepacked oneDNN ops fused with their ReLU (what freezing buys on a CPU) from a
    C++ wrapper; no gradient is kept, and inductor's global settings are as they were once the call returns."""
    import torch._inductor.config as inductor_config
    from torch._inductor.utils import run_and_get_code

    torch._dynamo.reset()
    torch.manual_seed(0)
    model = instantiate(compose("train", ["model=table2_row6"]).model).eval()
    inputs = example_inputs(model, batch=1, seed=3)
    compiled = compile_for_inference(model)
    first, code = run_and_get_code(compiled, *inputs)  # the compilation, and the code it generated
    t = compiled(*inputs)
    with torch.no_grad():
        expected = model(*inputs)
    assert t.shape == (1, 3) and not t.requires_grad
    torch.testing.assert_close(t, expected, atol=1e-6, rtol=1e-5)
    torch.testing.assert_close(first, t, atol=0, rtol=0)
    code = "\n".join(code)
    assert "inductor_entry_impl" in code  # the C++ wrapper's entry point: no Python between the kernels
    if torch.backends.mkldnn.is_available():  # a convolution prepacked and fused with its ReLU, as oneDNN runs it
        assert re.search(r"_convolution_pointwise(\.default)?\([^;\n]*[\"']relu[\"']", code), code[:2000]
    assert inductor_config.freezing is False and inductor_config.cpp_wrapper is False
