"""The implementation published with the paper (github.com/tudelft/PoseNet_Planar, GPL-3.0), timed beside ours.

Nothing of it is copied here: ``load(DIR)`` imports its ``models`` package from a checkout the user gives
(``python -m benchmarks.models --published DIR``), and the functions below drive it the way its ``train.py`` and
``main.py`` do: a self-supervised training step is two forward passes (1→2 and 2→1, batch 16 each) whose per-block
photometric residuals go through its Charbonnier, weighted per block, then backward and Adam (lr 2e-4); inference
is one pair in eval mode without gradients.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import torch

# Our paper rows and the published architecture that builds each (its params.py: arch, number of blocks).
ROWS = {"table1_row6": ("PoseNet_ICSTN_Standard", 3), "table2_row4": ("PoseNet_ICSTN_Pyramid", 4),
        "table2_row6": ("PoseNet_ICSTN_FPE", 3)}
BLOCK_WEIGHTS = {3: [0.2, 0.3, 0.5], 4: [0.1, 0.2, 0.3, 0.4]}  # its params.py
SHARING = {"none": (False, False), "conv": (False, True), "fc": (True, False), "all": (True, True)}


def load(checkout: str | Path):
    """The published ``models`` and ``util`` modules, imported from ``checkout`` (its folder names are generic:
    ``models``, ``util``, ``warp``; they are imported under those names and left in ``sys.modules``)."""
    checkout = Path(checkout).resolve()
    if not (checkout / "models" / "icstnStandard.py").is_file():
        raise SystemExit(f"--published {checkout}: not a checkout of tudelft/PoseNet_Planar "
                         "(no models/icstnStandard.py); git clone https://github.com/tudelft/PoseNet_Planar")
    sys.path.insert(0, str(checkout))
    try:
        return importlib.import_module("models"), importlib.import_module("util")
    finally:
        sys.path.remove(str(checkout))


def build(modules, row: str, share: str, image_hw: tuple[int, int]):
    """The published network of ``row`` (self-supervised, on the CPU), or ``None`` for a row it does not build."""
    if row not in ROWS:
        return None
    models, _ = modules
    arch, blocks = ROWS[row]
    share_fc, share_conv = SHARING[share]
    return models.__dict__[arch](["trans"] * blocks, image_hw[0], image_hw[1], torch.device("cpu"), True,
                                 share_fc_weights=share_fc, share_conv_weights=share_conv)


def make_step(modules, net, batch):
    """One bidirectional self-supervised training step, as its ``train.py`` does it."""
    _, util = modules
    img1, img2, homo8_12, homo8_21 = batch
    weights = BLOCK_WEIGHTS[net.num_blocks]
    optimizer = torch.optim.Adam(net.parameters(), lr=2e-4, betas=(0.9, 0.999))
    net.train()

    def step():
        forward, backward = net(img1, img2, homo8_12), net(img2, img1, homo8_21)
        loss = sum(w * (torch.mean(util.charbonnier(forward[k])) + torch.mean(util.charbonnier(backward[k])))
                   for k, w in enumerate(weights))
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()

    return step


def make_inference(net, inputs):
    net.eval()

    def infer():
        with torch.no_grad():
            net(*inputs)

    return infer


__all__ = ["ROWS", "build", "load", "make_inference", "make_step"]
