"""The space-to-depth training pass of strided convolutions (``posenet_lab.models.layers``) is the same function."""

import pytest
import torch
import torch.nn.functional as F

from posenet_lab.models.layers import Conv2d, conv2d, space_to_depth_conv2d, space_to_depth_training


@pytest.mark.parametrize(
    "channels, kernel, stride, hw",
    [(1, 7, 4, (224, 320)), (2, 7, 4, (37, 53)), (2, 5, 2, (30, 41)), (3, 3, 2, (17, 16)), (1, 3, 3, (20, 22))],
)
def test_space_to_depth_matches_the_strided_convolution(channels, kernel, stride, hw):
    """Outputs and the gradients of input, weight and bias agree with ``F.conv2d`` (float64), including sizes
    that are not multiples of the stride and kernels smaller than it."""
    generator = torch.Generator().manual_seed(kernel * 10 + stride)
    x = torch.rand(3, channels, *hw, generator=generator, dtype=torch.float64, requires_grad=True)
    weight = torch.randn(5, channels, kernel, kernel, generator=generator, dtype=torch.float64, requires_grad=True)
    bias = torch.randn(5, generator=generator, dtype=torch.float64, requires_grad=True)
    padding = (kernel - 1) // 2
    reference = F.conv2d(x, weight, bias, stride=stride, padding=padding)
    ours = space_to_depth_conv2d(x, weight, bias, stride, padding)
    assert ours.shape == reference.shape
    torch.testing.assert_close(ours, reference, rtol=0, atol=1e-12)
    upstream = torch.randn(reference.shape, generator=generator, dtype=torch.float64)
    expected = torch.autograd.grad(reference, (x, weight, bias), upstream)
    got = torch.autograd.grad(ours, (x, weight, bias), upstream)
    for name, e, g in zip(("input", "weight", "bias"), expected, got):
        torch.testing.assert_close(g, e, rtol=0, atol=1e-10, msg=f"gradient of the {name}")


def test_the_layer_takes_the_space_to_depth_path_only_where_it_is_meant_to(monkeypatch):
    """Training a strided few-channel layer goes through space-to-depth; evaluation, no-grad, wide inputs and the
    switch run the plain convolution; both give the same numbers."""
    calls = []
    import posenet_lab.models.layers as layers

    real = layers.space_to_depth_conv2d
    monkeypatch.setattr(layers, "space_to_depth_conv2d", lambda *a: calls.append(a[0].shape) or real(*a))
    torch.manual_seed(0)
    first, wide = conv2d(1, 8, 7, 4), conv2d(16, 8, 3, 2)
    assert isinstance(first, Conv2d) and isinstance(first, torch.nn.Conv2d)
    x, x_wide = torch.rand(2, 1, 32, 48), torch.rand(2, 16, 32, 48)
    trained = first(x)
    assert len(calls) == 1
    wide(x_wide)
    with torch.no_grad():
        plain = first(x)
    first.eval()
    first(x)
    first.train()
    with space_to_depth_training(False):
        first(x)
    assert len(calls) == 1
    torch.testing.assert_close(trained, plain, rtol=0, atol=1e-5)


def test_dilated_or_grouped_layers_keep_the_plain_convolution():
    """Only what space_to_depth_conv2d computes takes it: a dilated, grouped or reflect-padded layer does not."""
    x = torch.rand(2, 2, 24, 24, requires_grad=True)
    for layer in (Conv2d(2, 4, 3, stride=2, padding=1, dilation=2), Conv2d(2, 4, 3, stride=2, padding=1, groups=2),
                  Conv2d(2, 4, 3, stride=2, padding=1, padding_mode="reflect")):
        assert not layer._square_and_plain()
        torch.testing.assert_close(layer(x), torch.nn.Conv2d.forward(layer, x))
