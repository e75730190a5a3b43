"""The network family: every model config builds and trains (exports: test_model_export.py; bad configs and
inputs, the registries and the summary: test_model_registries.py) and the paper's configs match its tables."""

from __future__ import annotations

import copy
import math

import pytest
import torch

from posenet_lab.geometry import with_translation
from posenet_lab.models import PoseNet
from posenet_lab.models.describe import count_parameters
from posenet_lab.models.deploy import example_inputs
from posenet_lab.models.paper import ALIASES, PAPER_ROWS, format_millions, paper_row
from posenet_lab.models.receptive_field import conv_output_size

from .helpers import MODELS, build

PAPER_MODELS = [name for name in MODELS if paper_row(name) is not None]


# ------------------------------------------------------------------------------------------------------------
# Every config (paper or not)


@pytest.mark.parametrize("name", MODELS)
def test_config_builds_trains_and_gives_every_block_output(name):
    torch.manual_seed(0)
    model = build(name).train()
    img1, img2, pose = example_inputs(model, batch=2)
    feature_shapes = []
    hooks = [
        block.body.register_forward_hook(lambda module, args, out: feature_shapes.append(tuple(out.shape[1:])))
        for block in model.blocks
    ]
    if isinstance(model, PoseNet):
        out = model.cascade(img1, img2, pose)
        assert len(out.t_cam2) == len(model.blocks)
        assert all(t.shape == (2, 3) for t in out.t_cam2)
        assert len(out.img2_warped) == len(out.valid) == len(model.blocks) + 1
        assert all(w.shape == (2, 1, 224, 320) for w in out.img2_warped)
        prediction = out.t_cam2[-1]
        assert torch.equal(model(img1, img2, pose), prediction)
    else:
        prediction = model(img1, img2, pose)
        assert prediction.shape == (2, 2)
    for hook in hooks:
        hook.remove()
    # The feature-map sizes derived from the bodies' paths (which size the heads) are the real ones.
    assert feature_shapes[: len(model.blocks)] == list(model.block_output_shapes())
    prediction.square().sum().backward()
    grads = [p.grad for p in model.parameters()]
    assert all(g is not None and torch.isfinite(g).all() for g in grads)
    assert any(g.abs().sum() > 0 for g in grads)


def _receptive_interval(path, size: int, centre: int) -> tuple[int, int]:
    """First and last input pixel (of ``size``) that output pixel ``centre`` sees through ``path``."""
    sizes = [size]
    for kernel, stride in path:
        sizes.append(conv_output_size(sizes[-1], kernel, stride))
    lo = hi = centre
    for (kernel, stride), in_size in zip(reversed(path), reversed(sizes[:-1])):
        pad = (kernel - 1) // 2
        lo, hi = max(lo * stride - pad, 0), min(hi * stride - pad + kernel - 1, in_size - 1)
    return lo, hi


def _leaky_copy(body: torch.nn.Module) -> torch.nn.Module:
    """A float64 copy of ``body`` with ReLUs made leaky, so that no gradient is cut off by a dead unit."""
    body = copy.deepcopy(body).double()
    for module in list(body.modules()):
        for child_name, child in module.named_children():
            if isinstance(child, torch.nn.ReLU):
                setattr(module, child_name, torch.nn.LeakyReLU(0.1))
    return body


@pytest.mark.parametrize("name", MODELS)
def test_receptive_fields_are_computed_from_the_layers(name):
    """Each body's ``path`` is what its modules do: the input pixels that move the centre output pixel."""
    torch.manual_seed(0)
    model = build(name).eval()
    fields = model.receptive_fields()
    assert len(fields) == len(model.blocks) == len(model.block_convs())
    assert all(rf >= 1 and scale >= 1 for rf, scale in fields)
    assert all(convs == len(block.path) >= 1 for convs, block in zip(model.block_convs(), model.blocks))
    inputs = []
    hooks = [
        block.body.register_forward_pre_hook(lambda module, args: inputs.append(args[0].shape))
        for block in model.blocks
    ]
    with torch.no_grad():
        model(*example_inputs(model, batch=1))
    for hook in hooks:
        hook.remove()
    checked = set()
    for block, shape in zip(model.blocks, inputs):
        layout = (type(block.body).__name__, tuple(block.body.path), tuple(shape))
        if layout in checked:  # repeated blocks: the same layers, other weights
            continue
        checked.add(layout)
        x = torch.rand(shape, dtype=torch.float64, requires_grad=True)
        y = _leaky_copy(block.body)(x)
        centre = (y.shape[2] // 2, y.shape[3] // 2)
        y[0, :, centre[0], centre[1]].sum().backward()
        rows = torch.nonzero(x.grad.abs().sum(dim=(0, 1, 3))).flatten()
        cols = torch.nonzero(x.grad.abs().sum(dim=(0, 1, 2))).flatten()
        seen = ((int(rows[0]), int(rows[-1])), (int(cols[0]), int(cols[-1])))
        expected = tuple(_receptive_interval(block.body.path, shape[2 + i], centre[i]) for i in range(2))
        assert seen == expected, f"{name}: {type(block.body).__name__}.path disagrees with its layers"


# ------------------------------------------------------------------------------------------------------------
# The paper's configs


def test_every_paper_row_has_a_config():
    assert set(PAPER_ROWS) <= set(MODELS)
    assert set(ALIASES) <= set(MODELS) and set(ALIASES.values()) <= set(PAPER_ROWS)
    expected = {f"table1_row{i}" for i in range(1, 9)} | {f"table2_row{i}" for i in range(1, 7)}
    assert expected | {"table4_row1", "table4_row2"} <= set(PAPER_MODELS)


def test_configs_outside_the_paper_have_no_paper_figures():
    assert "icstn3_separable" in MODELS and paper_row("icstn3_separable") is None
    assert set(PAPER_MODELS) < set(MODELS)


@pytest.mark.parametrize("name", PAPER_MODELS)
def test_config_matches_the_paper(name):
    model = build(name)
    paper = paper_row(name)
    if paper["params"] is not None:
        assert format_millions(count_parameters(model)) == paper["params"]
    assert model.receptive_fields() == paper["receptive_fields"]
    assert model.block_convs() == paper["convs"]


@pytest.mark.parametrize("alias,row", sorted(ALIASES.items()))
def test_alias_builds_the_same_network_as_its_row(alias, row):
    torch.manual_seed(3)
    a = build(alias)
    torch.manual_seed(3)
    b = build(row)
    inputs = example_inputs(a)
    assert a.name == alias
    with torch.no_grad():
        assert torch.equal(a.eval()(*inputs), b.eval()(*inputs))


def test_average_pooling_is_one_override_away():
    bilinear = build("pyramid4")
    pooled = build("pyramid4", "model.downsample=avgpool")
    assert pooled.downsample_mode == "avgpool"
    assert count_parameters(pooled) == count_parameters(bilinear)
    img1, img2, pose = example_inputs(pooled)
    assert pooled(img1, img2, pose).shape == (2, 3)


def test_initialisation_follows_the_paper():
    model = build("icstn3")
    for module in model.modules():
        if isinstance(module, torch.nn.Conv2d):
            fan_in = module.in_channels * module.kernel_size[0] * module.kernel_size[1]
            fan_out = module.out_channels * module.kernel_size[0] * module.kernel_size[1]
            bound = math.sqrt(6.0 / (fan_in + fan_out))
            assert module.weight.abs().max() <= bound
            assert module.weight.abs().max() > 0.9 * bound  # uniform over the whole Glorot range
            assert torch.count_nonzero(module.bias) == 0
        elif isinstance(module, torch.nn.Linear):
            assert module.weight.abs().max() <= 1 / math.sqrt(module.in_features)
            assert torch.count_nonzero(module.bias) == 0


@pytest.mark.parametrize(
    "name,share,params",
    [("icstn3_share_all", "all", 417_299), ("icstn3_share_fc", "fc", 1_221_171)],
)
def test_shared_weights_are_one_module(name, share, params):
    model = build(name)
    assert count_parameters(model) == params
    first = model.blocks[0]
    for block in model.blocks[1:]:
        assert (block.body is first.body) == (share == "all")
        assert block.head is first.head
    img1, img2, pose = example_inputs(model)
    model(img1, img2, pose).sum().backward()
    assert first.head.fc.weight.grad is not None


def test_the_prior_pose_is_refined_not_replaced():
    torch.manual_seed(0)
    model = build("icstn3").eval()
    img1, img2, pose = example_inputs(model)
    prior = with_translation(pose, torch.tensor([0.05, -0.02, 0.01]))
    with torch.no_grad():
        zero_prior = model.cascade(img1, img2, pose)
        with_prior = model.cascade(img1, img2, prior)
    # A different initial guess changes the first warp, hence the first block's input.
    assert not torch.allclose(zero_prior.img2_warped[0], with_prior.img2_warped[0])
    assert not torch.allclose(zero_prior.t_cam2[0], with_prior.t_cam2[0])


@pytest.mark.parametrize("name", ["table2_row6", "table1_row6"])
def test_each_pair_is_predicted_from_its_own_images(name):
    # a batch is many pairs, not one: no pair's images reach another pair's prediction
    torch.manual_seed(0)
    model = build(name).eval()
    img1, img2, pose = example_inputs(model, batch=3, seed=2)
    with torch.no_grad():
        together = model(img1, img2, pose)
        alone = torch.cat([model(img1[k : k + 1], img2[k : k + 1], pose[k : k + 1]) for k in range(3)])
        swapped = model(img2, img1, pose)
    assert torch.allclose(together, alone, atol=1e-6)
    assert not torch.allclose(together, swapped, atol=1e-4)  # which image is which still matters


def test_a_feature_block_sees_image_1s_features_beside_the_derotated_image_2s():
    torch.manual_seed(0)
    model = build("table2_row6").eval()
    img1, img2, pose = example_inputs(model, batch=2, seed=3)
    seen = []
    model.blocks[0].body.register_forward_hook(lambda module, inputs, output: seen.append(inputs[0]))
    with torch.no_grad():
        out = model.cascade(img1, img2, pose)
        level = model.levels[0]
        first = model.extractor(img1)[level - 1]
        second = model.extractor(out.img2_warped[0])[level - 1]  # image 2 derotated (and moved by the prior)
    channels = first.shape[1]
    assert torch.allclose(seen[0][:, :channels], first, atol=1e-6)
    assert torch.allclose(seen[0][:, channels:], second, atol=1e-6)


def test_bf16_autocast_keeps_geometry_in_float32():
    torch.manual_seed(0)
    model = build("pyramid4").eval()
    img1, img2, pose = example_inputs(model)
    with torch.no_grad():
        reference = model(img1, img2, pose)
        with torch.autocast("cpu", dtype=torch.bfloat16):
            out = model.cascade(img1, img2, pose)
    assert out.t_cam2[-1].dtype == torch.float32
    assert out.img2_warped[0].dtype == torch.float32
    assert torch.allclose(out.t_cam2[-1], reference, atol=0.05 * reference.abs().max() + 1e-3)
