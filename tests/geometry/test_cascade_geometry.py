"""Geometry of the cascade: composing increments, warping at pyramid and feature levels, the prior pose."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from hydra.utils import instantiate

from data_gen.pairs import PairGenerator
from posenet_lab.configs import compose
from posenet_lab.geometry import (
    euler_to_rotation,
    homo8_rotation,
    homo8_translation,
    homography_from_homo8,
    intrinsics_at_stride,
    pair_homo8,
    pixel_homography,
    residual_homography,
    warp_by_homography,
    with_translation,
    without_prior,
)
from posenet_lab.models.deploy import example_inputs


@pytest.fixture(scope="module")
def generated_pairs():
    """Four generated pairs: images ``(4, 1, 224, 320)`` in [0, 1] and their mid-exposure homo8 targets."""
    cfg = compose("generate", ["progress=false", "workers=1", "num_pairs=4", "seed=11"])
    records = PairGenerator(cfg).generate(range(4)).records
    img1 = torch.from_numpy(np.stack([r.img1 for r in records]))[:, None].float() / 255
    img2 = torch.from_numpy(np.stack([r.img2 for r in records]))[:, None].float() / 255
    poses = torch.from_numpy(np.stack([r.poses for r in records]))
    return img1, img2, pair_homo8(poses, "mid", "12").float()


def build(name: str):
    return instantiate(compose("train", [f"model={name}"]).model).eval()


def feed_increments(model, increments):
    """Make block k of ``model`` predict ``increments[k]`` (``(B, 3)``, camera 1's frame)."""
    calls = iter(increments)
    model._block_outputs = lambda block, x: (next(calls), None)


def masked_error(img1, warped, valid):
    return float(((warped - img1).abs() * valid).sum() / valid.sum())


@pytest.mark.parametrize("name", ["icstn3", "pyramid4", "fpe3", "table1_row4"])
def test_ground_truth_increments_warp_as_well_as_the_direct_warp(name, generated_pairs):
    img1, img2, gt = generated_pairs
    model = build(name)
    pose = without_prior(gt)
    cam2_R_cam1 = euler_to_rotation(homo8_rotation(gt))
    total_cam1 = (cam2_R_cam1.transpose(1, 2) @ homo8_translation(gt)[:, :, None]).squeeze(-1)
    n = len(model.blocks)
    shares = torch.linspace(1, 2, n) / torch.linspace(1, 2, n).sum()  # unequal parts, summing to one
    feed_increments(model, [total_cam1 * s for s in shares])
    with torch.no_grad():
        out = model.cascade(img1, img2, pose)
    assert torch.allclose(out.t_cam2[-1], homo8_translation(gt), atol=1e-6)

    direct, direct_valid = warp_by_homography(img2, pixel_homography(homography_from_homo8(gt), model.K))
    assert (out.img2_warped[-1] - direct).abs().max() < 1e-3  # t composed in float32 vs given
    assert torch.equal(out.valid[-1], direct_valid)
    error_cascade = masked_error(img1, out.img2_warped[-1], out.valid[-1])
    error_derotated = masked_error(img1, out.img2_warped[0], out.valid[0])
    assert error_cascade == pytest.approx(masked_error(img1, direct, direct_valid), rel=1e-4)
    assert error_cascade < 0.35 * error_derotated


@pytest.mark.parametrize("name", ["icstn3", "pyramid4", "fpe3"])
def test_zero_increments_keep_the_initial_translation(name):
    model = build(name)
    img1, img2, pose = example_inputs(model, batch=3)
    pose = with_translation(pose, torch.tensor([[0.05, -0.03, 0.02], [0.0, 0.1, -0.05], [-0.2, 0.0, 0.0]]))
    feed_increments(model, [torch.zeros(3, 3)] * len(model.blocks))
    with torch.no_grad():
        out = model.cascade(img1, img2, pose)
    for t in out.t_cam2:
        assert torch.equal(t, homo8_translation(pose))
    # Every stage warps with the prior, the same as the derotation stage.
    for warped in out.img2_warped[1:]:
        assert torch.allclose(warped, out.img2_warped[0])


def test_prior_pose_set_to_the_truth_needs_no_increment(generated_pairs):
    img1, img2, gt = generated_pairs
    model = build("icstn3")
    feed_increments(model, [torch.zeros(4, 3)] * 3)
    with torch.no_grad():
        out = model.cascade(img1, img2, gt)
    direct, _ = warp_by_homography(img2, pixel_homography(homography_from_homo8(gt), model.K))
    assert torch.allclose(out.img2_warped[0], direct, atol=1e-5)


def smooth_image(height=224, width=320):
    v, u = torch.meshgrid(torch.arange(height, dtype=torch.float32), torch.arange(width, dtype=torch.float32),
                          indexing="ij")
    image = 0.5 + 0.2 * torch.sin(u / 23.0) * torch.cos(v / 17.0) + 0.1 * torch.sin((u + 2 * v) / 41.0)
    return image[None, None]


def test_feature_maps_are_warped_with_intrinsics_at_their_stride(generated_pairs):
    _, _, gt = generated_pairs
    K = intrinsics_at_stride(torch.eye(3), 1)
    from posenet_lab.geometry import Intrinsics

    K = Intrinsics().matrix(torch.float32)
    image = smooth_image().expand(4, 1, 224, 320)
    norm_H = homography_from_homo8(gt)
    full, valid = warp_by_homography(image, pixel_homography(norm_H, K))
    stride = 4
    # A stride-4 padded convolution centres feature pixel j on image pixel 4 j: subsample there.
    features = image[..., ::stride, ::stride]
    level, level_valid = warp_by_homography(features, pixel_homography(norm_H, intrinsics_at_stride(K, stride)))
    reference = full[..., ::stride, ::stride]
    inside = (level_valid * valid[..., ::stride, ::stride]).bool()
    assert inside.float().mean() > 0.5
    assert (level - reference).abs()[inside].max() < 0.01
    # The full-resolution intrinsics would put the features in the wrong place.
    wrong, _ = warp_by_homography(features, pixel_homography(norm_H, K))
    assert (wrong - reference).abs()[inside].max() > 0.05


def test_residual_homography_finishes_a_derotated_warp(generated_pairs):
    _, _, gt = generated_pairs
    from posenet_lab.geometry import Intrinsics, homography_from_rtn, rtn_from_homo8

    K = Intrinsics().matrix(torch.float32)
    image = smooth_image().expand(4, 1, 224, 320)
    cam2_R_cam1, t_cam2, n_cam1 = rtn_from_homo8(gt)
    cam2_H_derotated = homography_from_rtn(cam2_R_cam1, torch.zeros_like(t_cam2), n_cam1)
    derotated, derotated_valid = warp_by_homography(image, pixel_homography(cam2_H_derotated, K))
    cam2_H_cam1 = homography_from_rtn(cam2_R_cam1, t_cam2, n_cam1)
    remaining = residual_homography(cam2_H_derotated, cam2_H_cam1)
    two_step, two_step_valid = warp_by_homography(derotated, pixel_homography(remaining, K))
    direct, direct_valid = warp_by_homography(image, pixel_homography(cam2_H_cam1, K))
    # Pixels whose two-step sample reads only valid derotated pixels (it is zero beyond its own border).
    through, _ = warp_by_homography(derotated_valid, pixel_homography(remaining, K))
    inside = (through > 0.999) & (two_step_valid * direct_valid).bool()
    assert inside.float().mean() > 0.5
    assert (two_step - direct).abs()[inside].max() < 0.01
