"""Model configs that cannot work and inputs that do not fit are named; block kinds and heads come from their
registries; the summary command line describes the configs."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
import torch

from posenet_lab.models import ModelConfigError, TiltNet, bodies
from posenet_lab.models.deploy import example_inputs
from posenet_lab.models.bodies import BODIES, Body, ConvStack, DenseStack, ResidualStack
from posenet_lab.models.heads import HEADS
from posenet_lab.models.paper import paper_row
from posenet_lab.summary import main as summary_main

from .helpers import MODELS, block_kinds, build


# ------------------------------------------------------------------------------------------------------------
# Bad input


@pytest.mark.parametrize(
    "shapes,match",
    [
        ({"img1": (2, 1, 112, 160)}, r"img1 must have shape \(B, 1, 224, 320\)"),
        ({"img2": (2, 3, 224, 320)}, r"img2 must have shape \(B, 1, 224, 320\)"),
        ({"pose": (2, 6)}, r"pose must have shape \(B, 8\)"),
        ({"pose": (2, 8, 1)}, r"pose must have shape \(B, 8\)"),
    ],
)
@pytest.mark.parametrize("name", ["icstn3", "pyramid4", "table4_row1"])
def test_bad_input_names_the_tensor(name, shapes, match):
    model = build(name)
    tensors = dict(zip(("img1", "img2", "pose"), example_inputs(model)))
    for key, shape in shapes.items():
        tensors[key] = torch.rand(shape)
    with pytest.raises(ValueError, match=match):
        model(**tensors)


def test_integer_images_are_rejected():
    model = build("icstn3")
    img1, img2, pose = example_inputs(model)
    with pytest.raises(ValueError, match="img1 must be a float tensor"):
        model((img1 * 255).to(torch.uint8), img2, pose)


def test_mismatched_batches_are_rejected():
    model = build("icstn3")
    img1, img2, pose = example_inputs(model, batch=2)
    with pytest.raises(RuntimeError, match="same batch size"):
        model(img1, img2[:1], pose)


@pytest.mark.parametrize(
    "name,overrides,match",
    [
        ("pyramid4", ["model.blocks.0.scale=64"], r"model.blocks\[0\].scale=64 is deeper than the image allows"),
        ("pyramid4", ["model.blocks.0.scale=3"], r"scale=3 must be a power of two"),
        ("pyramid4", ["model.share=conv"], r"model.share=conv: block 2's convolution layers"),
        ("pyramid4", ["model.share=fc"], r"model.share=fc: block 3's fully connected layer"),
        ("icstn3", ["model.share=everything"], r"model.share='everything' is unknown"),
        ("icstn3", ["model.downsample=nearest"], r"model.downsample='nearest' is unknown"),
        ("icstn3", ["model.blocks.0.kernels=[7,5]"], r"channels, kernels, strides must be non-empty lists"),
        ("icstn3", ["model.blocks.0.kernels=[7,4,3,3,3]"], r"kernel sizes must be odd"),
        ("icstn3", ["+model.blocks.0.widths=[1]"], r"unknown settings \['widths'\]"),
        ("fpe3", ["model.blocks.0.level=4"], r"model.blocks\[0\].level=4 must be between 1 and"),
        ("fpe3", ["+model.blocks.0.scale=2"], r"model.blocks\[0\].scale is for image pyramids"),
        ("table1_row3", ["model.blocks.0.widths=[32,96,96,96,96]"], r"the stem ends with 48 channels"),
    ],
)
def test_impossible_configs_name_the_setting(name, overrides, match):
    # Hydra wraps the ModelConfigError of the constructor; its message reaches the user unchanged.
    with pytest.raises(Exception, match=match):
        build(name, *overrides)


# ------------------------------------------------------------------------------------------------------------
# Block kinds and heads: registries


def test_block_kinds_are_the_registered_bodies():
    assert {"conv", "dense", "residual", "separable"} <= set(BODIES.available())
    assert all(issubclass(BODIES.get(kind), Body) for kind in BODIES.available())
    assert set(HEADS.available()) == {"fc", "mean"}


def test_every_body_module_is_discovered():
    """A kind is one file in posenet_lab/models/bodies/: imported by the package, no list to edit."""
    files = {path.stem for path in Path(bodies.__file__).parent.glob("*.py")}
    registered = {BODIES.get(kind).__module__.rsplit(".", 1)[1] for kind in BODIES.names()}
    assert files - {"__init__", "base", "parts"} == registered


def test_every_block_kind_has_a_config():
    used = set().union(*(block_kinds(name) for name in MODELS))
    assert set(BODIES.available()) <= used


def test_bodies_declare_their_settings_and_default_activation():
    assert list(ConvStack.settings()) == ["channels", "kernels", "strides", "activation"]
    assert ConvStack.required_settings() == ["channels", "kernels", "strides"]
    assert ResidualStack.required_settings() == ["stem_channels", "stem_strides", "widths", "units", "out_channels"]
    assert ConvStack.default_activation() == "relu"
    assert DenseStack.default_activation() == ResidualStack.default_activation() == "leaky_relu"
    assert isinstance(build("icstn3").blocks[0].body.layers[1], torch.nn.ReLU)
    assert isinstance(build("table1_row2").blocks[0].body.act, torch.nn.LeakyReLU)
    assert isinstance(build("icstn3", "+model.blocks.0.activation=leaky_relu").blocks[0].body.layers[1],
                      torch.nn.LeakyReLU)


def test_unknown_kind_names_the_setting_and_lists_the_kinds():
    with pytest.raises(Exception, match=re.escape(
        f"model.blocks[0].kind='transformer' is unknown; expected one of {BODIES.available()}"
    )):
        build("icstn3", "model.blocks.0.kind=transformer")


def test_unknown_head_names_the_setting_and_lists_the_heads():
    with pytest.raises(Exception, match=re.escape(
        f"model.blocks[0].head='attention' is unknown; expected one of {HEADS.available()}"
    )):
        build("icstn3", "+model.blocks.0.head=attention")


@pytest.mark.parametrize(
    "name,overrides,match",
    [
        ("icstn3", ["+model.blocks.0.kernel=[3]"],
         r"model.blocks\[0\]: unknown settings \['kernel'\] for kind 'conv' \(did you mean 'kernels' instead of "
         r"'kernel'\?\); allowed \['channels', 'kernels', 'strides', 'activation'\]"),
        ("icstn3_separable", ["+model.blocks.0.stage_convs=2"],
         r"model.blocks\[0\]: unknown settings \['stage_convs'\] for kind 'separable'; allowed \['channels'"),
        ("icstn3", ["~model.blocks.0.strides"], r"model.blocks\[0\]: missing settings \['strides'\] for kind 'conv'"),
        ("table1_row3", ["~model.blocks.0.units"],
         r"model.blocks\[0\]: missing settings \['units'\] for kind 'residual'"),
        ("icstn3_separable", ["model.blocks.0.kernels=[7,4,3,3,3]"], r"model.blocks\[0\]: kernel sizes must be odd"),
    ],
)
def test_unknown_or_missing_settings_are_named(name, overrides, match):
    with pytest.raises(Exception, match=match):
        build(name, *overrides)


def test_tilt_net_rejects_cascade_settings():
    with pytest.raises(ModelConfigError, match="model.block.repeat"):
        TiltNet(block={"kind": "conv", "channels": [8], "kernels": [3], "strides": [2], "repeat": 3})


# ------------------------------------------------------------------------------------------------------------
# Summary CLI


def test_summary_writes_the_description(tmp_path, capsys):
    out = tmp_path / "summary.json"
    assert summary_main(["model=pyramid4", f"out={out}"]) == 0
    data = json.loads(out.read_text())
    assert data["params"] == 1_385_548
    assert data["params_millions"] == "1.386M"
    assert data["receptive_fields"] == [[15, 8], [23, 4], [39, 2], [55, 1]]
    assert data["receptive_fields_text"] == "15×8; 23×4; 39×2; 55"
    assert data["block_output_shapes"] == [[128, 7, 10], [128, 7, 10], [256, 7, 10], [256, 7, 10]]
    assert data["macs"] > 1e8
    assert all(data["matches_paper"].values())


def test_summary_of_all_configs_is_a_markdown_table(capsys):
    assert summary_main(["model=all"]) == 0
    table = capsys.readouterr().out
    rows = [line for line in table.splitlines() if line.startswith("| ") and "config" not in line]
    assert [row.split(" | ")[0].lstrip("| ") for row in rows] == MODELS
    for name, row in zip(MODELS, rows):
        assert row.rstrip().endswith("| yes |" if paper_row(name) else "| – |"), row
    separable = rows[MODELS.index("icstn3_separable")].split(" | ")
    assert separable[2] == separable[4] == separable[6] == "–"  # no paper figures beside it


def test_summary_rejects_an_unknown_model():
    with pytest.raises(SystemExit, match="unknown model config 'resnet50'"):
        summary_main(["model=resnet50"])
