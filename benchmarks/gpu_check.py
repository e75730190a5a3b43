"""What one GPU gives, in at most about 5 minutes: ``make gpu-check`` (``python -m benchmarks.gpu_check``).

On whatever CUDA device it finds, for the rows of the paper's GPU experiments (Table I row 6, Table II rows 4 and 6;
Table III row 4 is Table II row 4 self-supervised), it prints:
- training samples/s of the paper's step (both directions, photometric multi-stage loss, Adam) at batch 16, 64 and
  256 pairs, in float32, under bf16 autocast, and ``torch.compile``d (bf16; the network and loss, as training's
  ``compile.enabled=true`` compiles them), with the peak memory of each; the network as ``experiment=gpu_paper/<row>``
  trains it (its ``channels_last``);
- online generation: pairs/s of ``data=online`` with the batched torch renderer (100 renders per exposure) on the
  device;
- batch-1 latency: eager, ONNX Runtime (its CUDA provider when installed, else it says which it used), and a
  ``torch.export`` program;
- the projected minutes to the paper's sample count (25 epochs x 82,172 pairs x 2 directions) at the best rate (a
  compiled step's compilation, timed as its first call, included).
Every figure of a row is measured in the same run as the others, so they compare with each other, not with a
figure from another day or card. The steps run as ``experiment=gpu_paper/<row>`` trains (its ``channels_last`` and
``trainer.benchmark``, cuDNN's choice of algorithm for the fixed input size).

Made for a short lease of a GPU (:func:`plan`): the quick figures of every row first, the compiled steps last;
what would start after ``--budget-s`` is skipped and marked so; a figure that fails records its error in its cell
and the run goes on; ``--out`` is rewritten after every figure, so a run stopped from outside leaves what it measured.

Without a GPU it says so and runs a dry run of the same code on the CPU: the same functions, batch 2, one timed
step, ``torch.compile`` with the ``eager`` backend (no C++ toolchain needed), so that CI checks the code paths the
GPU run takes. The dry run's figures are not GPU figures.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import torch
from hydra.utils import instantiate

from benchmarks.models import make_step, median_ms, training_batch
from posenet_lab.configs import CONF_DIR, compose
from posenet_lab.machine import describe_machine, machine_line
from posenet_lab.models.deploy import example_inputs, export_onnx, export_program
from posenet_lab.training.compiled import CompileSettings

ROWS = {"table1_row6": "Table I row 6", "table2_row4": "Table II row 4 / Table III row 4",
        "table2_row6": "Table II row 6"}
PAPER_SAMPLES = 25 * 82172 * 2  # epochs x training pairs x directions
MODES = ("fp32", "bf16", "compiled")


def timed(fn, repeats: int, warmup: int, device: str) -> float:
    """Median seconds of ``fn`` (synchronised on CUDA), by :func:`benchmarks.models.median_ms`."""
    def run():
        fn()
        if device == "cuda":
            torch.cuda.synchronize()
    return median_ms(run, repeats, warmup) / 1000


def training_config(name: str):
    """The config a GPU run of row ``name`` trains with: ``experiment=gpu_paper/<name>`` where there is one (its
    model and its ``channels_last``), else ``model=<name>`` with the defaults."""
    if (CONF_DIR / "experiment" / "gpu_paper" / f"{name}.yaml").is_file():
        return compose("train", [f"experiment=gpu_paper/{name}"])
    return compose("train", [f"model={name}"])


def training_rate(name: str, pairs: int, mode: str, device: str, repeats: int, compile_backend: str) -> dict:
    """Samples/s (both directions: 2 per pair) and peak memory of the paper's step at ``pairs`` pairs."""
    torch.manual_seed(0)
    cfg = training_config(name)
    model = instantiate(cfg.model).to(device).train()
    model = model.to(memory_format=torch.channels_last) if cfg.channels_last else model
    torch.backends.cudnn.benchmark = bool(cfg.trainer.get("benchmark") or False)  # as Lightning sets it for the run
    if device == "cuda":
        torch.cuda.reset_peak_memory_stats()
    compiled = None
    if mode == "compiled":  # every row and batch compiles the same function: a fresh cache, not dynamo's recompiles
        torch._dynamo.reset()
        compiled = CompileSettings(enabled=True, backend=compile_backend)
    step = make_step(model, training_batch(model, pairs=pairs, device=device), mode != "fp32", device, compiled)
    out = {}
    if compiled is not None:  # the first call compiles: once per run, added to the projected minutes
        out["compile_s"] = timed(step, 1, warmup=0, device=device)
    seconds = timed(step, repeats, warmup=1, device=device)
    out.update(samples_per_s=2 * pairs / seconds, step_ms=1000 * seconds)
    if device == "cuda":
        out["peak_memory_gib"] = torch.cuda.max_memory_allocated() / 2**30
    return out


def latency(name: str, device: str, repeats: int, workdir: Path) -> dict:
    """Batch-1 milliseconds: eager, ONNX Runtime and a ``torch.export`` program."""
    import onnxruntime as ort

    model = instantiate(compose("train", [f"model={name}"]).model).eval()
    inputs = example_inputs(model, batch=1)
    exported = export_program(model, workdir / f"{name}.pt2")
    onnx_path = export_onnx(model, workdir / f"{name}.onnx", program=exported)
    program = exported.module()
    wanted = "CUDAExecutionProvider" if device == "cuda" else "CPUExecutionProvider"
    provider = wanted if wanted in ort.get_available_providers() else "CPUExecutionProvider"
    session = ort.InferenceSession(str(onnx_path), providers=[provider])
    feeds = {n: x.numpy() for n, x in zip(("img1", "img2", "pose"), inputs)}
    model, program_inputs = model.to(device), [x.to(device) for x in inputs]
    program = program.to(device) if hasattr(program, "to") else program
    with torch.inference_mode():
        out = {"eager_ms": 1000 * timed(lambda: model(*program_inputs), repeats, 3, device),
               "torch_export_ms": 1000 * timed(lambda: program(*program_inputs), repeats, 3, device)}
    out["onnxruntime_ms"] = 1000 * timed(lambda: session.run(None, feeds), repeats, 3, "cpu")
    out["onnxruntime_provider"] = provider
    return out


def online_generation(device: str, pairs: int) -> float:
    """Pairs/s of ``data=online`` as a training run renders them: :class:`~posenet_lab.data.online.OnlinePairs`
    with the batched torch renderer on ``device``, 100 renders per exposure (``data_gen=paper``)."""
    from posenet_lab.data.online import OnlinePairs

    online = OnlinePairs("paper", renderer="torch", device=device)
    online[10_000]  # warm-up: textures, first kernels
    start = time.perf_counter()
    for index in range(pairs):
        online[index]
    return pairs / (time.perf_counter() - start)


@dataclass(frozen=True)
class Figure:
    """One cell of the results: the keys that lead to it in the results (``rows, <row>, train, fp32_b16``) and the
    call that measures it."""

    keys: tuple[str, ...]
    measure: Callable[[], dict | float]


def plan(rows: list[str], batches: tuple[int, ...], device: str, repeats: int, backend: str,
         workdir: Path) -> list[Figure]:
    """The figures in the order they are measured, what a short lease of a GPU needs most coming first: the eager
    steps of every row at every batch (seconds each), the batch-1 latencies, online generation, and last the compiled
    steps (each compiles anew, tens of seconds on a GPU), the recipe's batch (the largest) first."""
    def step(name: str, pairs: int, mode: str) -> Figure:
        return Figure(("rows", name, "train", f"{mode}_b{pairs}"),
                      lambda: training_rate(name, pairs, mode, device, repeats, backend))

    figures = [step(name, pairs, mode) for name in rows for pairs in batches for mode in ("fp32", "bf16")]
    figures += [Figure(("rows", name, "latency"), lambda name=name: latency(name, device, 20 * repeats, workdir))
                for name in rows]
    online_pairs = 40 if device == "cuda" else 2
    figures.append(Figure(("online_generation_pairs_per_s",), lambda: online_generation(device, online_pairs)))
    figures += [step(name, pairs, "compiled") for pairs in sorted(batches, reverse=True) for name in rows]
    return figures


def attempt(measure: Callable[[], dict | float]) -> dict | float | str:
    """``measure()``, or what stopped it: one failing figure (a compiler error, a missing provider, too little
    memory) is recorded in its cell, with the traceback on stderr, and the run goes on to the next."""
    try:
        return measure()
    except torch.cuda.OutOfMemoryError:
        torch.cuda.empty_cache()
        return "out of memory"
    except Exception as error:  # the figure's cell names the error; the others still get measured
        traceback.print_exc()
        torch._dynamo.reset()
        first_line = (str(error).strip().splitlines() or [""])[0][:200]
        return f"failed: {type(error).__name__}: {first_line}"


def save(results: dict, out: Path) -> None:
    """Write ``results`` so that a reader never sees half a file: after every figure, so that a run stopped at a
    lease's limit leaves what it measured (``complete`` is false until the end)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    partial = out.with_name(out.name + ".partial")
    partial.write_text(json.dumps(results, indent=2) + "\n")
    partial.replace(out)


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget-s", type=float, default=270.0, help="skip what would start after this (seconds)")
    parser.add_argument("--out", default="outputs/benchmarks/gpu_check.json",
                        help="the results as JSON, rewritten after every figure")
    parser.add_argument("--rows", default=",".join(ROWS))
    args = parser.parse_args(argv)
    gpu = torch.cuda.is_available()
    device = "cuda" if gpu else "cpu"
    card = torch.cuda.get_device_name() if gpu else None
    batches, repeats, backend = ((16, 64, 256), 5, "inductor") if gpu else ((2,), 1, "eager")
    start = time.perf_counter()
    machine = describe_machine()
    print(f"{machine_line(machine)}; " + (f"GPU: {card}" if gpu else
          "no GPU found (torch.cuda.is_available() is False): a CPU dry run of the same code paths, batch 2; its "
          "figures are not GPU figures"), flush=True)
    results: dict = {"device": card or "cpu (dry run)", "torch": torch.__version__, "dry_run": not gpu,
                     "machine": machine, "complete": False, "rows": {}}
    rows = [r.strip() for r in args.rows.split(",")]
    for name in rows:
        results["rows"][name] = {"paper": ROWS.get(name, name),
                                 "train": {f"{mode}_b{pairs}": "not reached" for pairs in batches for mode in MODES},
                                 "latency": "not reached"}
    results["online_generation_pairs_per_s"] = "not reached"
    out = Path(args.out)
    with tempfile.TemporaryDirectory() as tmp:
        for figure in plan(rows, batches, device, repeats, backend, Path(tmp)):
            over = time.perf_counter() - start > args.budget_s
            value = "skipped (budget)" if over else attempt(figure.measure)
            *parents, last = figure.keys
            cell = results
            for key in parents:
                cell = cell[key]
            cell[last] = value
            print(f"  {' '.join(figure.keys[1:] if parents else figure.keys)}: {value}", flush=True)
            save(results, out)
    for row in results["rows"].values():
        measured = [v for v in row["train"].values() if isinstance(v, dict)]
        if measured:  # the fastest way to the paper's samples, a compiled step's compilation included
            minutes = [(PAPER_SAMPLES / v["samples_per_s"] + v.get("compile_s", 0.0)) / 60 for v in measured]
            row["best_samples_per_s"] = max(v["samples_per_s"] for v in measured)
            row["paper_scale_minutes"] = min(minutes)
    results["seconds"] = time.perf_counter() - start
    results["complete"] = True
    print(report(results))
    save(results, out)
    print(f"wrote {out}")
    return results


def _cell(value, key: str, digits: int = 0) -> str:
    return f"{value[key]:.{digits}f}" if isinstance(value, dict) else str(value)


def report(results: dict) -> str:
    """The table for docs/measurements.md (samples/s; peak GiB in brackets on a GPU; a compiled step's compilation)."""
    keys = sorted({k for row in results["rows"].values() for k in row["train"]},
                  key=lambda k: (int(k.split("_b")[1]), MODES.index(k.split("_b")[0])))
    lines = [f"device: {results['device']} (torch {results['torch']})",
             "| row | " + " | ".join(keys) + " | batch-1 eager / ORT / torch.export ms | minutes to paper scale |",
             "|---|" + "---|" * (len(keys) + 2)]
    for name, row in results["rows"].items():
        cells = []
        for k in keys:
            v = row["train"].get(k)
            cell = _cell(v, "samples_per_s")
            if isinstance(v, dict) and "peak_memory_gib" in v:
                cell += f" ({v['peak_memory_gib']:.1f})"
            if isinstance(v, dict) and "compile_s" in v:
                cell += f" [{v['compile_s']:.0f} s to compile]"
            cells.append(cell)
        lat = row.get("latency")
        lat_cell = (f"{lat['eager_ms']:.2f} / {lat['onnxruntime_ms']:.2f} ({lat['onnxruntime_provider']}) / "
                    f"{lat['torch_export_ms']:.2f}" if isinstance(lat, dict) else str(lat))
        minutes = f"{row['paper_scale_minutes']:.0f}" if "paper_scale_minutes" in row else "–"
        lines.append(f"| {name} ({row['paper']}) | " + " | ".join(cells) + f" | {lat_cell} | {minutes} |")
    gen = results["online_generation_pairs_per_s"]
    lines.append(f"online generation (torch renderer, 100 renders per exposure): "
                 f"{gen:.1f} pairs/s" if isinstance(gen, float) else f"online generation: {gen}")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
