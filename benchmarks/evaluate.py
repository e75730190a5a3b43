"""Evaluation throughput: ``python -m benchmarks.evaluate [--pairs N] [--model icstn3]``.

Pairs per second of the network (an untrained one of ``--model``; speed does not depend on the weights) in eager
mode at batch 32 and batch 1, and of every feature-based baseline (one pair at a time), on freshly generated
pairs of the paper's envelope, warm-up excluded. The reference measured in the same run is the zero baseline's
bookkeeping alone: reading the pairs and computing the metrics, with no estimation at all.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np
import torch
from hydra.utils import instantiate

from data_gen.pipeline import generate
from posenet_lab.baselines import FeatureBaseline, available
from posenet_lab.configs import compose
from posenet_lab.data import PairDataset
from posenet_lab.geometry import Intrinsics, without_prior
from posenet_lab.metrics.pair_epe import method_metrics


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--pairs", type=int, default=64)
    parser.add_argument("--model", default="icstn3")
    parser.add_argument("--out", default="outputs/benchmarks/evaluate.json")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "pairs"
        generate(compose("generate", [f"out={root}", "progress=false", f"num_pairs={args.pairs}", "split=test"]))
        dataset = PairDataset(root, "native", "mid")
        items = [dataset[i] for i in range(len(dataset))]
    truth = torch.stack([item["homo8"] for item in items]).double()
    pose = without_prior(truth).float()
    img1 = torch.stack([item["img1"] for item in items])
    img2 = torch.stack([item["img2"] for item in items])
    K = Intrinsics().matrix().numpy()
    rows = {}

    start = time.perf_counter()
    method_metrics(np.zeros((len(truth), 3)), truth.numpy(), None, None, 1000)
    rows["reference: metrics alone"] = len(truth) / (time.perf_counter() - start)

    net = instantiate(compose("train", [f"model={args.model}"]).model).eval()
    with torch.inference_mode():
        for batch in (32, 1):
            net(img1[:batch], img2[:batch], pose[:batch])  # warm-up
            start = time.perf_counter()
            for first in range(0, len(truth), batch):
                net(img1[first:first + batch], img2[first:first + batch], pose[first:first + batch])
            rows[f"network {args.model}, batch {batch}"] = len(truth) / (time.perf_counter() - start)

    u8 = lambda x: (x[0] * 255).round().to(torch.uint8).numpy()  # noqa: E731
    for name in available():
        baseline = FeatureBaseline(name)
        baseline.estimate(u8(img1[0]), u8(img2[0]), pose[0].double().numpy(), K)  # warm-up
        failures = 0
        start = time.perf_counter()
        for i in range(len(truth)):
            failures += not baseline.estimate(u8(img1[i]), u8(img2[i]), pose[i].double().numpy(), K).ok
        rows[f"baseline {name} (failures {failures}/{len(truth)})"] = len(truth) / (time.perf_counter() - start)

    print(f"{len(truth)} pairs, {torch.get_num_threads()} threads")
    print("| method | pairs/s |\n|---|---|")
    for name, rate in rows.items():
        print(f"| {name} | {rate:.1f} |")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(rows, indent=2) + "\n")


if __name__ == "__main__":
    main()
