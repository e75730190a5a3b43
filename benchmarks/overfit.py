"""Does a loss learn? ``python -m benchmarks.overfit [--pairs 16] [--steps 80] [--data DIR] [train overrides...]``.

Trains a fresh network on one fixed batch of training pairs (both directions, as training does) with the
configured loss, optimizer and warm-up, and prints the batch's end-point error every ``--every`` steps next to the
zero-translation prediction's, measured on the same batch, with how far each block's translation moves the image
centre (pixels) and the norm of the gradient over each block's weights. A loss that cannot bring its own batch well
below zero will not train a network; one that sends the error up by orders of magnitude diverges (a first Adam step
too large for a narrow basin, for example: try ``optimizer.warmup_steps``). Minutes on 2 cores, no data written.

Examples::

    python -m benchmarks.overfit loss=photometric
    python -m benchmarks.overfit loss=photometric_ssim optimizer.lr=1e-3 optimizer.warmup_steps=40

The default data is the quickstart's training split (``make demo`` generates it); the default model and learning
rate are the quickstart's (``model=table2_row6``, ``optimizer.lr=1e-3``), overridable like any train setting.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path
from types import SimpleNamespace

import torch
from hydra.utils import instantiate

from posenet_lab.configs import compose
from posenet_lab.data import PairDataset
from posenet_lab.geometry import homo8_translation
from posenet_lab.train import build_module
from posenet_lab.training import PoseNetModule


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", default="outputs/data/quickstart/train", help="a native training split")
    parser.add_argument("--target", default="mid", help="label target of the pairs (data.target)")
    parser.add_argument("--pairs", type=int, default=16)
    parser.add_argument("--steps", type=int, default=80)
    parser.add_argument("--every", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("overrides", nargs="*", help="train settings, e.g. loss=photometric_ssim")
    args = parser.parse_args(argv)
    if not (Path(args.data) / "zarr.json").exists():
        raise SystemExit(f"error: --data {args.data} is not a native data set (make demo generates the default)")

    # No warm-up unless asked for (optimizer.warmup_steps or warmup_pairs): one batch, a few steps.
    cfg = compose("train", ["model=table2_row6", "optimizer.lr=1e-3", "optimizer.warmup_pairs=0", *args.overrides])
    torch.manual_seed(args.seed)
    dataset = PairDataset(args.data, "native", args.target)
    if len(dataset) < args.pairs:
        raise SystemExit(f"error: --pairs {args.pairs} but {args.data} holds {len(dataset)} pairs")
    samples = [dataset[i] for i in range(args.pairs)]
    batch = PoseNetModule.training_batch({k: torch.stack([s[k] for s in samples]) for k in ("img1", "img2", "homo8")},
                                         bidirectional=bool(cfg.bidirectional))
    truth = homo8_translation(batch.homo8_true)
    with tempfile.TemporaryDirectory() as figures:
        module = build_module(cfg, instantiate(cfg.model), Path(figures))
    net, loss = module.net, module.loss
    optimizer = module.optimizer_factory(net.parameters())
    zero_epe = float(truth.norm(dim=1).mean())
    history = []

    for step in range(args.steps + 1):
        out = net.cascade(batch.img1, batch.img2, batch.pose_input, return_warps=loss.needs_warps)
        value = loss(batch, out).total
        due = step % args.every == 0 or step == args.steps
        if due:
            with torch.no_grad():
                epe = float((out.final("t") - truth).norm(dim=1).mean()) if loss.trains == "t" else float("nan")
                # how far each block's translation moves the image centre, in pixels (x and y at fx)
                moved_px = [float(t[:, :2].norm(dim=1).mean() * net.K[0, 0]) for t in out.t_cam2]
            history.append({"step": step, "loss": value.item(), "epe": epe, "block_t_px": moved_px})
            print(f"step {step:4d}  loss {value.item():.4f}  EPE {epe:.4f}  (zero prediction {zero_epe:.4f})  "
                  f"|t| per block {' '.join(f'{px:.1f}' for px in moved_px)} px", end="", flush=True)
        if step == args.steps:
            print()
            break

        def closure(value=value, due=due):
            optimizer.zero_grad()
            value.backward()
            if due:  # the gradient's norm over each block's weights
                norms = [float(torch.linalg.vector_norm(torch.cat([p.grad.flatten() for p in block.parameters()
                                                                   if p.grad is not None])))
                         for block in net.blocks]
                history[-1]["block_grad_norm"] = norms
                print(f"  grad per block {' '.join(f'{g:.2e}' for g in norms)}", flush=True)
            return value

        # the module's own step, warm-up included (in pairs: one batch of --pairs pairs a step)
        module.trainer = SimpleNamespace(global_step=step, datamodule=SimpleNamespace(batch_size=args.pairs),
                                         world_size=1, accumulate_grad_batches=1)
        module.optimizer_step(0, step, optimizer, closure)
    result = {"overrides": args.overrides, "pairs": args.pairs, "samples": int(truth.shape[0]),
              "zero_epe": zero_epe, "history": history}
    print(json.dumps({"final_epe": history[-1]["epe"], "zero_epe": zero_epe}))
    return result


if __name__ == "__main__":
    main()
