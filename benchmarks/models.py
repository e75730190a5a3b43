"""Network speed: ``python -m benchmarks.models [--models icstn3,fpe3] [--repeats N]``.

For every paper row (Tables I, II and IV):
- the bidirectional training step: batch 16 pairs in both directions (32 samples), forward with every stage's
  warp, multi-stage loss (photometric, self-supervised; the tilt loss for Table IV), backward and Adam, in float32
  and under bf16 autocast, in float32 with the first layers' space-to-depth training pass turned off
  (``posenet_lab.models.layers.space_to_depth_training``: what that setting buys), and in both precisions with the
  network in channels-last memory format (training's ``channels_last=true``);
- batch-1 inference in eager mode, ONNX Runtime, a ``torch.export`` program, a TorchScript trace and
  ``compile_for_inference`` (inductor, the weights frozen in: evaluation's ``backend=inductor``), with the seconds
  of that compilation (``--no-inductor`` leaves it out; it needs a C++ compiler on a CPU);
- with ``--compile [BACKEND]``, the float32 and bf16 steps with training's ``compile.enabled=true`` (timed in turn
  with the others) and the seconds of their compilation.

Each figure is printed next to a reference measured in the same run: the same blocks' convolutions and fully
connected layers alone on ready-made inputs (no warps, no geometry, no loss), the floor the cascade adds to.
With ``--published DIR`` (a checkout of github.com/tudelft/PoseNet_Planar), the paper's own implementation of
Table I row 6 and Table II rows 4 and 6 is timed in the same run on the same inputs (``benchmarks/published.py``),
its steps and ours in turn (one of each per repeat, with ours in float32, bf16 and without space-to-depth and the
bare blocks, so that the machine's drift within the run reaches every figure alike),
and the ratios are printed: float32 against its float32, and our bf16-autocast step (what training uses where the
CPU computes bf16 natively) against the same. On a CUDA machine the GPU figures are added. Both run with glibc's
malloc keeping freed memory, as training does (``keep_freed_memory``; ``--default-malloc`` leaves it as it is).
"""

from __future__ import annotations

import argparse
import copy
import json
import tempfile
from collections.abc import Callable
from pathlib import Path

import torch
from hydra.utils import instantiate

from benchmarks.timing import interleaved_median_ms, median_ms
from posenet_lab.allocator import keep_freed_memory
from posenet_lab.configs import compose
from posenet_lab.geometry import with_translation
from posenet_lab.losses import Loss, PhotometricLoss, TiltLoss
from posenet_lab.machine import machine_line
from posenet_lab.models.layers import space_to_depth_training
from posenet_lab.precision import native_bf16
from posenet_lab.training import PoseNetModule
from posenet_lab.training.compiled import CompileSettings
from posenet_lab.models.deploy import (
    compile_for_inference,
    example_inputs,
    export_onnx,
    export_program,
    export_torchscript,
    onnx_session,
)

PAPER_ROWS = [f"table1_row{i}" for i in range(1, 9)] + [f"table2_row{i}" for i in range(1, 7)]
PAPER_ROWS += ["table4_row1", "table4_row2"]


def training_batch(model, pairs: int = 16, device="cpu"):
    img1, img2, homo8 = example_inputs(model, batch=pairs, seed=5)
    homo8 = with_translation(homo8, (torch.rand(pairs, 3) - 0.5) * 0.2)
    return [x.to(device) for x in (img1, img2, homo8)]


def paper_loss(model) -> Loss:
    """The loss the paper trains the row with: photometric for translation networks, tilt for tilt heads."""
    loss = next(loss for loss in (PhotometricLoss(), TiltLoss()) if loss.trains in model.output_names)
    loss.bind(model)
    return loss


def make_step(model, batch, bf16: bool, device: str, compiled: CompileSettings | None = None):
    """One optimisation step of the paper's bidirectional training; its network and loss through ``compiled``
    (training's ``compile`` setting: the same function, :mod:`posenet_lab.training.compiled`) when given."""
    optimizer = torch.optim.Adam(model.parameters(), lr=2e-4, betas=(0.9, 0.999))
    img1, img2, homo8 = batch
    data = PoseNetModule.training_batch({"img1": img1, "img2": img2, "homo8": homo8}, bidirectional=True)
    step_loss = (compiled or CompileSettings()).step_loss(model, paper_loss(model))

    def step():
        with torch.autocast(device_type=device, dtype=torch.bfloat16, enabled=bf16):
            loss, _ = step_loss(data)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        if device == "cuda":
            torch.cuda.synchronize()

    return step


def bare_blocks(model, device: str):
    """The reference: each block's layers on an input of its shape, forward and backward, batch 32."""
    inputs = []
    for k, block in enumerate(model.blocks):
        extractor = getattr(model, "extractor", None)
        if extractor is not None:
            level = model.levels[k]
            channels = 2 * extractor.channels[level - 1]
            stride = extractor.strides_to(level)
        else:
            channels, stride = 2, getattr(model, "scales", [1] * len(model.blocks))[k]
        h, w = model.image_hw[0] // stride, model.image_hw[1] // stride
        inputs.append(torch.rand(32, channels, h, w, device=device))

    def step():
        loss = sum(block(x).square().mean() for block, x in zip(model.blocks, inputs))
        loss.backward()
        if device == "cuda":
            torch.cuda.synchronize()

    return step


def without_space_to_depth(step):
    """``step`` with the first layers' space-to-depth training pass turned off (the ``space_to_depth`` setting)."""

    def run():
        with space_to_depth_training(False):
            step()

    return run


def inference_forms(model, workdir: Path, inductor: bool = True) -> tuple[dict, dict[str, float]]:
    """The batch-1 inference forms, and the seconds the inductor form's compilation (its first call) takes."""
    model = model.eval()
    inputs = example_inputs(model, batch=1)
    exported = export_program(model, workdir / "model.pt2")
    program = exported.module()
    traced = export_torchscript(model, workdir / "model.torchscript.pt")
    session = onnx_session(export_onnx(model, workdir / "model.onnx", program=exported))
    feeds = {name: x.numpy() for name, x in zip(("img1", "img2", "pose"), inputs)}
    forms = {
        "eager": lambda: model(*inputs),
        "onnxruntime": lambda: session.run(None, feeds),
        "torch_export": lambda: program(*inputs),
        "torchscript": lambda: traced(*inputs),
    }
    seconds = {}
    if inductor:
        torch._dynamo.reset()  # each row is a new module: a fresh cache keeps dynamo under its recompile limit
        compiled = compile_for_inference(model)
        forms["inductor"] = lambda: compiled(*inputs)
        seconds["inductor_compile_s"] = median_ms(forms["inductor"], 1, warmup=0) / 1000  # the compilation
    return forms, seconds


def published_forms(published, name: str, model, batch) -> dict[str, Callable]:
    """The published implementation of row ``name`` (CPU): its training step on ``batch``, the batch ours trains on,
    and a maker of its batch-1 inference on the inputs ours is timed on (which puts its network in eval mode: make
    it once the training steps are timed); ``{}`` for a row it does not implement."""
    from benchmarks import published as paper_code

    torch.manual_seed(0)
    share = str(compose("train", [f"model={name}"]).model.get("share", "none"))
    net = paper_code.build(published, name, share, tuple(model.image_hw))
    if net is None:
        return {}
    data = PoseNetModule.training_batch({"img1": batch[0], "img2": batch[1], "homo8": batch[2]}, bidirectional=True)
    half = len(batch[0])
    inputs = (data.img1[:half], data.img2[:half], data.pose_input[:half], data.pose_input[half:])
    return {"train_step": paper_code.make_step(published, net, inputs),
            "make_infer": lambda: paper_code.make_inference(net, example_inputs(model, batch=1))}


def compiled_steps(model, batch, device: str, backend: str) -> tuple[dict[str, Callable], dict[str, float]]:
    """The float32 and bf16 steps with training's ``compile.enabled=true`` (``compile.backend=backend``), each
    called once here: the steps, and the seconds of those first calls (the compilation, which a run pays once)."""
    torch._dynamo.reset()
    steps, seconds = {}, {}
    for key, bf16, compile_key in (("train_step_compiled", False, "compile_s"),
                                   ("train_step_bf16_compiled", True, "compile_bf16_s")):
        steps[key] = make_step(model, batch, bf16, device, CompileSettings(enabled=True, backend=backend))
        seconds[compile_key] = median_ms(steps[key], 1, warmup=0) / 1000  # the first call: the compilation
    return steps, seconds


def bench_row(name: str, repeats: int, devices: list[str], published=None, compile_backend: str | None = None,
              inductor: bool = True) -> dict:
    """One row's figures. The published implementation's training step and inference (``published``: its
    modules, :func:`benchmarks.published.load`) are timed in turn with ours (:func:`interleaved_median_ms`);
    with ``compile_backend`` also our steps through ``torch.compile`` (:func:`compiled_steps`); with ``inductor``
    the inference form :func:`~posenet_lab.models.deploy.compile_for_inference`."""
    torch.manual_seed(0)
    model = instantiate(compose("train", [f"model={name}"]).model)
    row: dict = {"model": name}
    cpu_batch = training_batch(model)
    theirs = {} if published is None else published_forms(published, name, model, cpu_batch)
    for device in devices:
        model = model.to(device).train()
        batch = cpu_batch if device == "cpu" else training_batch(model, device=device)
        prefix = "" if device == "cpu" else "cuda_"
        steps = {"train_step": make_step(model, batch, False, device),
                 "train_step_bf16": make_step(model, batch, True, device),
                 "train_step_plain_conv": without_space_to_depth(make_step(model, batch, False, device)),
                 "bare_blocks": bare_blocks(model, device)}
        channels_last = copy.deepcopy(model).to(memory_format=torch.channels_last)  # channels_last=true, same weights
        steps.update(train_step_channels_last=make_step(channels_last, batch, False, device),
                     train_step_bf16_channels_last=make_step(channels_last, batch, True, device))
        if compile_backend is not None:
            compiled, seconds = compiled_steps(model, batch, device, compile_backend)
            steps.update(compiled)
            row.update({prefix + key: value for key, value in seconds.items()})
        if device == "cpu" and theirs:
            steps["published_train_step"] = theirs["train_step"]
        for key, ms in interleaved_median_ms(steps, repeats, device, warmup=2).items():
            row[("" if key.startswith("published") else prefix) + key + "_ms"] = ms
    model = model.cpu()
    with tempfile.TemporaryDirectory() as tmp, torch.inference_mode():
        forms, seconds = inference_forms(model, Path(tmp), inductor)
        forms = {f"infer_{form}": fn for form, fn in forms.items()}
        row.update(seconds)
        if theirs:
            forms["published_infer"] = theirs["make_infer"]()
        for key, ms in interleaved_median_ms(forms, repeats, warmup=5, block=20).items():
            row[key + "_ms"] = ms
    if "cuda" in devices:
        model = model.cuda().eval()
        inputs = [x.cuda() for x in example_inputs(model, batch=1)]

        def gpu_infer():
            model(*inputs)
            torch.cuda.synchronize()

        with torch.inference_mode():
            row["cuda_infer_eager_ms"] = median_ms(gpu_infer, 20 * repeats, warmup=10)
    return row


def fmt(value) -> str:
    return "–" if value is None else f"{value:.1f}"


def table(rows: list[dict]) -> str:
    lines = [
        "| model | train step | bf16 | no space-to-depth | channels-last (bf16) | bare blocks (ref.) | published | "
        "infer eager | ORT | torch.export | TorchScript | inductor | published |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['model']} | {fmt(r['train_step_ms'])} | {fmt(r['train_step_bf16_ms'])} | "
            f"{fmt(r.get('train_step_plain_conv_ms'))} | {fmt(r.get('train_step_channels_last_ms'))} "
            f"({fmt(r.get('train_step_bf16_channels_last_ms'))}) | {fmt(r['bare_blocks_ms'])} | "
            f"{fmt(r.get('published_train_step_ms'))} | {fmt(r['infer_eager_ms'])} | "
            f"{fmt(r['infer_onnxruntime_ms'])} | {fmt(r['infer_torch_export_ms'])} | "
            f"{fmt(r['infer_torchscript_ms'])} | {fmt(r.get('infer_inductor_ms'))} | "
            f"{fmt(r.get('published_infer_ms'))} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--models", default=",".join(PAPER_ROWS), help="comma-separated model configs")
    parser.add_argument("--repeats", type=int, default=5, help="timed training steps per figure")
    parser.add_argument("--out", default="outputs/benchmarks/models.json")
    parser.add_argument("--published", metavar="DIR", help="a checkout of github.com/tudelft/PoseNet_Planar: time "
                        "its Table I row 6 and Table II rows 4 and 6 in the same run")
    parser.add_argument("--compile", metavar="BACKEND", nargs="?", const="inductor", help="also time the steps "
                        "with training's compile.enabled=true (float32 and bf16; default backend inductor, which "
                        "needs a C++ compiler on a CPU), and the seconds their compilation takes")
    parser.add_argument("--no-inductor", action="store_true", help="leave out the inference form compiled by "
                        "inductor (compile_for_inference: 20-45 s of compilation per row on a CPU, a C++ compiler)")
    parser.add_argument("--default-malloc", action="store_true", help="leave glibc's malloc as it is (training "
                        "sets keep_freed_memory: posenet_lab/allocator.py)")
    args = parser.parse_args()
    # As training does (keep_freed_memory: true), for this process: ours and the published code alike.
    kept = False if args.default_malloc else keep_freed_memory()
    published = None
    if args.published:
        from benchmarks import published as paper_code

        published = paper_code.load(args.published)
    devices = ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])
    print(f"{machine_line()}; {torch.get_num_threads()} threads, devices {devices}; times in ms (median); "
          f"malloc keeps freed memory: {kept}")
    rows = []
    for name in args.models.split(","):
        rows.append(bench_row(name.strip(), args.repeats, devices, published, args.compile, not args.no_inductor))
        r = rows[-1]
        print(f"{name}: train {r['train_step_ms']:.0f} (bf16 {r['train_step_bf16_ms']:.0f}, no space-to-depth "
              f"{r['train_step_plain_conv_ms']:.0f}, channels-last {r['train_step_channels_last_ms']:.0f} / bf16 "
              f"{r['train_step_bf16_channels_last_ms']:.0f}, bare blocks "
              f"{r['bare_blocks_ms']:.0f}), infer eager {r['infer_eager_ms']:.2f} ORT {r['infer_onnxruntime_ms']:.2f} "
              f"export {r['infer_torch_export_ms']:.2f} TorchScript {r['infer_torchscript_ms']:.2f}"
              + (f" inductor {r['infer_inductor_ms']:.2f} (compiled in {r['inductor_compile_s']:.0f} s)"
                 if "infer_inductor_ms" in r else ""), flush=True)
        if "train_step_compiled_ms" in r:
            print(f"{name}: compiled ({args.compile}) train {r['train_step_compiled_ms']:.0f} against "
                  f"{r['train_step_ms']:.0f} eager, bf16 {r['train_step_bf16_compiled_ms']:.0f} against "
                  f"{r['train_step_bf16_ms']:.0f}, in turn; compilation {r['compile_s']:.0f} s and "
                  f"{r['compile_bf16_s']:.0f} s", flush=True)
    print()
    print(table(rows))
    bf16 = "native on this CPU" if native_bf16("cpu") else "emulated on this CPU: training uses float32 here"
    for r in rows:
        if "published_train_step_ms" in r:
            fastest = min((k for k in r if k.startswith("infer_")), key=r.get)
            print(f"{r['model']}: training step {r['train_step_ms'] / r['published_train_step_ms']:.2f}x the published "
                  f"implementation's in this run, timed in turn (target <= 0.5; under bf16 autocast "
                  f"{r['train_step_bf16_ms'] / r['published_train_step_ms']:.2f}x, bf16 {bf16}; with "
                  f"channels_last=true {r['train_step_channels_last_ms'] / r['published_train_step_ms']:.2f}x, bf16 "
                  f"{r['train_step_bf16_channels_last_ms'] / r['published_train_step_ms']:.2f}x), fastest batch-1 "
                  f"inference {r[fastest] / r['published_infer_ms']:.2f}x ({fastest[len('infer_'):-len('_ms')]})")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(rows, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
