"""Where does a photometric loss lead? ``python -m benchmarks.photometric_landscape [--data DIR] [--pairs N]``.

For every pair of a data set, image 2 is warped into camera 1 with the IMU's rotation and a chosen translation
``t``, and each loss is measured per pair (no network involved):

* along the ray ``t = s * t_true`` from the zero prediction (``s = 0``) through the ground truth (``s = 1``) to
  ``s = 2``: whether the loss falls all the way to the truth, the ray's minimum, and the *slope ratio*, the loss's
  mean fall per unit of ``s`` over ``[0, 0.2]`` divided by the one over ``[0.8, 1]`` (below 1: a plateau around
  zero, the gradient a network starting at zero sees is weaker than near the truth);
* the *basin*: along each axis from the truth, how far ``t`` can move (distance-scaled units; 1 px at the image
  centre is ``1 / fx``) before the loss stops rising;
* at small offsets ``±delta`` along each axis: pairs whose truth is not lower than all six offsets are *not at
  the truth* (an ambiguous pair, e.g. a grating moved by half its period, or a wrong warp).

The losses compared are those of ``conf/loss`` (``--losses photometric_paper,photometric``; any train override
can follow, e.g. ``loss.levels=5``). Numbers are given per texture kind and motion size; ``--plot FILE.png``
draws the mean loss along the ray (each loss divided by its value at zero), ``--json FILE`` writes everything.
Minutes on 2 cores for 1,000 pairs; the default data is the default training data's validation split.

Examples::

    python -m benchmarks.photometric_landscape --data outputs/data/quick/val
    python -m benchmarks.photometric_landscape --data outputs/data/cpu_fast/val --pairs 1000 --plot landscape.png
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch
from hydra.utils import instantiate

from posenet_lab.configs import compose
from posenet_lab.data import PairDataset
from posenet_lab.geometry import (
    both_directions,
    homography_from_rtn,
    homo8_translation,
    pixel_homography,
    rtn_from_homo8,
    warp_by_homography,
)
from posenet_lab.losses import PhotometricLoss
from posenet_lab.models.cascade_io import default_intrinsics

RAY = np.round(np.linspace(0.0, 2.0, 21), 3)
BASIN_STEPS = np.array([0.005, 0.01, 0.02, 0.04, 0.06, 0.08, 0.12, 0.16, 0.24, 0.32])


def warp_with(img2, homo8, t_cam2, K):
    """Image 2 warped into camera 1 by the pair's rotation and the translation ``t_cam2 (B, 3)``."""
    cam2_R_cam1, _, n_cam1 = rtn_from_homo8(homo8)
    H = pixel_homography(homography_from_rtn(cam2_R_cam1, t_cam2, n_cam1), K)
    return warp_by_homography(img2, H)


def texture_kind(source: str | None) -> str:
    """``procedural:dead_leaves`` -> ``dead_leaves``; a photograph ``skimage:brick.png`` -> ``photo:brick``."""
    if not source:
        return "unknown"
    origin, _, name = source.partition(":")
    return name if origin == "procedural" else f"photo:{Path(name).stem}"


def motion_bin(t_true: torch.Tensor, fx: float) -> list[str]:
    """The image-centre motion of each pair in pixels, binned."""
    px = t_true[:, :2].norm(dim=1) * fx
    return ["<10 px" if p < 10 else "10-20 px" if p < 20 else "20-30 px" if p < 30 else ">=30 px" for p in px]


def descent_cosine(loss: PhotometricLoss, img1, img2, homo8, K, t) -> np.ndarray:
    """Per pair, the cosine between the loss's steepest descent at ``t (B, 3)`` and the way to the truth: what a
    network predicting ``t`` is told (1: straight to the truth, 0: no information, below 0: away from it)."""
    t = t.clone().requires_grad_(True)
    warped, valid = warp_with(img2, homo8, t, K)
    loss.pair_losses(img1, warped, valid, per_pair=True).sum().backward()
    to_truth = homo8_translation(homo8) - t.detach()
    return torch.nn.functional.cosine_similarity(-t.grad, to_truth, dim=1).numpy()


def landscape(loss: PhotometricLoss, img1, img2, homo8, K, delta: float) -> dict[str, np.ndarray]:
    """Per pair: the loss along the ray, at the axis offsets and along each axis out to the basin's edge, and the
    descent direction's cosine at zero and half-way."""
    t_true = homo8_translation(homo8)
    cosines = np.stack([descent_cosine(loss, img1, img2, homo8, K, s * t_true) for s in (0.0, 0.5)], 1)
    with torch.no_grad():
        return {"cosine": cosines, **_landscape(loss, img1, img2, homo8, K, delta, t_true)}


def _landscape(loss, img1, img2, homo8, K, delta, t_true) -> dict[str, np.ndarray]:
    def at(t):
        warped, valid = warp_with(img2, homo8, t, K)
        return loss.pair_losses(img1, warped, valid, per_pair=True).numpy()

    ray = np.stack([at(s * t_true) for s in RAY], axis=1)                       # (B, len(RAY))
    truth = ray[:, list(RAY).index(1.0)]
    offsets, basin = [], []
    for axis in range(3):
        step = torch.zeros(3)
        step[axis] = 1.0
        offsets += [at(t_true + sign * delta * step) for sign in (-1.0, 1.0)]
        widths = np.full(len(t_true), np.inf)
        for sign in (-1.0, 1.0):
            previous, edge = truth, np.full(len(t_true), np.inf)
            for u in BASIN_STEPS:
                value = at(t_true + sign * float(u) * step)
                fell = (value <= previous) & np.isinf(edge)
                edge[fell] = u
                previous = np.maximum(previous, value)
            widths = np.minimum(widths, edge)
        basin.append(widths)
    return {"ray": ray, "truth": truth, "offsets": np.stack(offsets, 1), "basin": np.stack(basin, 1)}


def summarise(result: dict[str, np.ndarray], groups: dict[str, list[str]]) -> dict:
    ray, truth, offsets = result["ray"], result["truth"], result["offsets"]
    at_truth = list(RAY).index(1.0)
    falls = np.all(np.diff(ray[:, : at_truth + 1], axis=1) < 0, axis=1)
    ray_min_at_truth = np.argmin(ray, axis=1) == at_truth
    not_at_truth = ~np.all(truth[:, None] < offsets, axis=1)
    i02, i08 = list(RAY).index(0.2), list(RAY).index(0.8)
    slope_zero = (ray[:, 0] - ray[:, i02]) / 0.2
    slope_truth = (ray[:, i08] - ray[:, at_truth]) / 0.2
    basin, cosine = result["basin"], result["cosine"]

    def block(mask):
        n = int(mask.sum())
        return {
            "pairs": n,
            "falls_to_truth": float(falls[mask].mean()) if n else float("nan"),
            "ray_minimum_at_truth": float(ray_min_at_truth[mask].mean()) if n else float("nan"),
            "not_at_truth": float(not_at_truth[mask].mean()) if n else float("nan"),
            "slope_ratio": float(np.median(slope_zero[mask] / np.maximum(slope_truth[mask], 1e-12))) if n else 0.0,
            "basin_median": [float(np.median(np.minimum(basin[mask, a], 1.0))) for a in range(3)] if n else [],
            "descent_cosine_at_zero": float(np.mean(cosine[mask, 0])) if n else float("nan"),
            "descent_cosine_half_way": float(np.mean(cosine[mask, 1])) if n else float("nan"),
        }

    out = {"all": block(np.ones(len(truth), bool))}
    for name, labels in groups.items():
        labels = np.asarray(labels)
        out[name] = {label: block(labels == label) for label in sorted(set(labels))}
    out["mean_ray"] = (ray / np.maximum(ray[:, :1], 1e-12)).mean(axis=0).tolist()
    return out


def print_summary(name: str, summary: dict) -> None:
    print(f"\n== loss {name}")
    print(f"{'group':26s} {'pairs':>5s} {'falls':>6s} {'min@GT':>7s} {'notGT':>6s} {'slope0/GT':>9s} "
          f"{'cos@0':>6s} {'cos@.5':>6s}  basin x/y/z")
    rows = [("all", summary["all"])]
    for group in ("texture", "motion"):
        rows += [(f"{group}: {label}", stats) for label, stats in summary[group].items()]
    for label, s in rows:
        basin = "/".join(f"{b:.3f}" for b in s["basin_median"])
        print(f"{label:26s} {s['pairs']:5d} {s['falls_to_truth']:6.2f} {s['ray_minimum_at_truth']:7.2f} "
              f"{s['not_at_truth']:6.3f} {s['slope_ratio']:9.2f} {s['descent_cosine_at_zero']:6.2f} "
              f"{s['descent_cosine_half_way']:6.2f}  {basin}")


def plot(summaries: dict[str, dict], path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.6), dpi=120)
    for name, summary in summaries.items():
        ax.plot(RAY, summary["mean_ray"], marker="o", ms=3, label=name)
    ax.axvline(1.0, color="grey", lw=0.8, ls="--")
    ax.set_xlabel("t = s * t_true  (0: zero prediction, 1: ground truth)")
    ax.set_ylabel("loss / loss at zero (mean of pairs)")
    ax.set_title("Photometric loss along the ray from zero to the truth")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    print(f"plot: {path}")


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", default="outputs/data/quick/val", help="a native data set (one split)")
    parser.add_argument("--target", default="mid", help="label target of the pairs (data.target)")
    parser.add_argument("--pairs", type=int, default=64)
    parser.add_argument("--batch", type=int, default=16)
    parser.add_argument("--losses", default="photometric_paper,photometric", help="conf/loss names, comma-separated")
    parser.add_argument("--reverse", action="store_true",
                        help="the pairs reversed (image 2 -> image 1), as the bidirectional batch adds them")
    parser.add_argument("--delta", type=float, default=0.01, help="axis offset (distance-scaled; 1 px = 1/fx)")
    parser.add_argument("--plot", default=None, help="a PNG of the mean loss along the ray")
    parser.add_argument("--json", default=None, help="write the summaries here")
    parser.add_argument("overrides", nargs="*", help="train settings for every loss, e.g. loss.levels=5")
    args = parser.parse_args(argv)
    if not (Path(args.data) / "zarr.json").exists():
        raise SystemExit(f"error: --data {args.data} is not a native data set (python -m data_gen.generate makes one)")
    dataset = PairDataset(args.data, "native", args.target)
    count = min(args.pairs, len(dataset))
    sources = dataset.sources() or [None] * len(dataset)
    samples = [dataset[i] for i in range(count)]
    img1 = torch.stack([s["img1"] for s in samples])
    img2 = torch.stack([s["img2"] for s in samples])
    homo8 = torch.stack([s["homo8"] for s in samples])
    if args.reverse:
        img1, img2, homo8 = (x[count:] for x in both_directions(img1, img2, homo8))
    height, width = img1.shape[-2:]
    intrinsics = default_intrinsics((height, width), None)  # the networks' camera: 90 deg across the width
    K = intrinsics.matrix(torch.float32)
    groups = {"texture": [texture_kind(sources[i]) for i in range(count)],
              "motion": motion_bin(homo8_translation(homo8), intrinsics.fx)}

    summaries = {}
    for name in [n.strip() for n in args.losses.split(",") if n.strip()]:
        loss = instantiate(compose("train", [f"loss={name}", *args.overrides]).loss)
        if not isinstance(loss, PhotometricLoss):
            raise SystemExit(f"error: --losses {name}: not a photometric loss ({type(loss).__name__})")
        parts = [landscape(loss, img1[i:i + args.batch], img2[i:i + args.batch], homo8[i:i + args.batch], K,
                           args.delta) for i in range(0, count, args.batch)]
        result = {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}
        summaries[name] = summarise(result, groups)
        print_summary(f"{name} ({loss!r})", summaries[name])
    if args.plot:
        plot(summaries, args.plot)
    if args.json:
        Path(args.json).write_text(json.dumps({"data": args.data, "pairs": count, "delta": args.delta,
                                               "ray": RAY.tolist(), "losses": summaries}, indent=1))
    return summaries


if __name__ == "__main__":
    main()
