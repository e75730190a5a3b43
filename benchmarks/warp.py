"""Homography warp speed: ``python -m benchmarks.warp [--batch 32] [--repeats 20] [--device cpu]``.

Ours, as the cascade calls it (``warp_by_homography`` with the destination -> source ``cam2_Hpix_cam1``),
against kornia's ``warp_perspective`` on the same batch (float32 ``B x 1 x 224 x 320`` images, homographies of
the paper's envelope). kornia takes the source -> destination homography, so its timing includes the batched 3x3
inverse a caller holding ``cam2_Hpix_cam1`` would need.

Rows: forward without the validity mask (kornia computes none), forward with it (what the photometric loss uses),
and forward + backward (gradients for the image and the homography, as in the feature cascade; ``sum`` as the
loss). Each figure is the median of ``--repeats`` runs after warm-up, ours and kornia's runs interleaved so that a
change of machine load hits both; the ratio is kornia's time over ours (above 1: ours is faster).
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Callable
from pathlib import Path

import torch

from benchmarks.timing import interleaved_median_ms
from posenet_lab.geometry import (
    IMAGE_HEIGHT,
    IMAGE_WIDTH,
    Intrinsics,
    homography_from_homo8,
    inverse_3x3,
    pixel_homography,
    warp_by_homography,
)

DEG = math.pi / 180
# Half-widths of the homo8 of one pair of the paper's envelope: tilt, relative rotation, distance-scaled translation.
ENVELOPE = [25 * DEG, 25 * DEG, 5 * DEG, 5 * DEG, 10 * DEG, 0.3, 0.3, 0.15]


def inputs(batch: int, device: torch.device, seed: int = 0) -> tuple[torch.Tensor, torch.Tensor]:
    """``img2 (B, 1, 224, 320)`` float32 and ``cam2_Hpix_cam1 (B, 3, 3)`` float32 of random envelope pairs."""
    generator = torch.Generator().manual_seed(seed)
    half_widths = torch.tensor(ENVELOPE, dtype=torch.float64)
    homo8 = (torch.rand(batch, 8, generator=generator, dtype=torch.float64) * 2 - 1) * half_widths
    cam2_Hpix_cam1 = pixel_homography(homography_from_homo8(homo8), Intrinsics().matrix())
    noise = torch.rand(batch, 1, IMAGE_HEIGHT + 4, IMAGE_WIDTH + 4, generator=generator)
    img2 = torch.nn.functional.avg_pool2d(noise, 5, stride=1)
    return img2.to(device), cam2_Hpix_cam1.float().to(device)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--batch", type=int, default=32)
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--out", default="outputs/benchmarks/warp.json")
    args = parser.parse_args()
    try:
        from kornia.geometry.transform import warp_perspective
    except ImportError as error:
        raise SystemExit(f"benchmarks.warp compares against kornia: pip install kornia ({error})") from None

    device = torch.device(args.device)
    img2, cam2_Hpix_cam1 = inputs(args.batch, device)
    hw = (IMAGE_HEIGHT, IMAGE_WIDTH)

    def ours(src: torch.Tensor, H: torch.Tensor, with_valid: bool = False) -> torch.Tensor:
        return warp_by_homography(src, H, with_valid=with_valid)[0]

    def theirs(src: torch.Tensor, H: torch.Tensor) -> torch.Tensor:
        return warp_perspective(src, inverse_3x3(H), hw, mode="bilinear", padding_mode="zeros", align_corners=True)

    with torch.no_grad():
        warped, valid = warp_by_homography(img2, cam2_Hpix_cam1)
        difference = ((warped - theirs(img2, cam2_Hpix_cam1)).abs() * valid).max().item()

    def forward(warp: Callable[..., torch.Tensor], **kwargs) -> Callable[[], None]:
        def run() -> None:
            with torch.no_grad():
                warp(img2, cam2_Hpix_cam1, **kwargs)

        return run

    def forward_backward(warp: Callable[..., torch.Tensor]) -> Callable[[], None]:
        def run() -> None:
            src = img2.detach().requires_grad_()
            H = cam2_Hpix_cam1.detach().requires_grad_()
            warp(src, H).sum().backward()

        return run

    rows = {}
    for label, fns in (
        ("forward", {"ours": forward(ours), "kornia": forward(theirs)}),
        ("forward, ours with validity mask", {"ours": forward(ours, with_valid=True), "kornia": forward(theirs)}),
        ("forward + backward", {"ours": forward_backward(ours), "kornia": forward_backward(theirs)}),
    ):
        ms = interleaved_median_ms(fns, args.repeats, device)
        rows[label] = {**ms, "kornia / ours": ms["kornia"] / ms["ours"]}

    import kornia

    print(f"warp of B={args.batch} x 1 x {hw[0]} x {hw[1]} float32 on {device} ({torch.get_num_threads()} threads), "
          f"median of {args.repeats}; torch {torch.__version__}, kornia {kornia.__version__}")
    print(f"largest difference of the warped images on valid pixels: {difference:.2e}")
    print("| pass | ours (ms) | kornia (ms) | kornia / ours | faster |\n|---|---|---|---|---|")
    for label, row in rows.items():
        faster = "ours" if row["kornia / ours"] > 1 else "kornia"
        print(f"| {label} | {row['ours']:.2f} | {row['kornia']:.2f} | {row['kornia / ours']:.2f} | {faster} |")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"batch": args.batch, "device": str(device), "threads": torch.get_num_threads(),
                               "max_difference": difference, "rows": rows}, indent=2) + "\n")


if __name__ == "__main__":
    main()
