"""The benchmark scripts' code paths (their figures are not asserted: no test may depend on timing).

``make gpu-check`` must run the same functions on a machine without a GPU (a CPU dry run), and the published
implementation's driver must build and step the paper's networks when a checkout of it is at hand."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
import torch

from benchmarks import gpu_check


@pytest.mark.skipif(torch.cuda.is_available(), reason="the dry run is what a machine without a GPU runs")
def test_gpu_check_dry_runs_every_code_path_on_the_cpu(tmp_path, capsys):
    # A budget no machine runs out of: with the default 270 s a loaded machine skipped steps and failed this test (the
    # budget's skipping is the next test's, with a budget of 0).
    results = gpu_check.main(["--rows", "table1_row6", "--budget-s", "1e9", "--out", str(tmp_path / "g.json")])
    printed = capsys.readouterr().out
    assert "no GPU found" in printed and "| table1_row6 (Table I row 6) |" in printed
    assert results["dry_run"] is True and json.loads((tmp_path / "g.json").read_text())["device"] == "cpu (dry run)"
    train = results["rows"]["table1_row6"]["train"]
    assert set(train) == {"fp32_b2", "bf16_b2", "compiled_b2"}
    assert all(v["samples_per_s"] > 0 for v in train.values())
    assert train["compiled_b2"]["compile_s"] > 0 and "compile_s" not in train["fp32_b2"]
    latency = results["rows"]["table1_row6"]["latency"]
    assert latency["onnxruntime_provider"] == "CPUExecutionProvider" and latency["torch_export_ms"] > 0
    assert results["rows"]["table1_row6"]["paper_scale_minutes"] > 0
    assert results["online_generation_pairs_per_s"] > 0


def test_gpu_check_marks_what_its_budget_leaves_out(tmp_path):
    results = gpu_check.main(["--rows", "table2_row6", "--budget-s", "0", "--out", str(tmp_path / "g.json")])
    assert set(results["rows"]["table2_row6"]["train"].values()) == {"skipped (budget)"}
    assert results["rows"]["table2_row6"]["latency"] == "skipped (budget)"
    assert "skipped (budget)" in gpu_check.report(results)



def _recorded_figures(monkeypatch, calls: list, fail_mode: str | None = None, stop_at_online: bool = False) -> None:
    """gpu_check's measurements replaced by recorders: what is under test is the order, the cells and the file."""
    def training_rate(name, pairs, mode, device, repeats, backend):
        calls.append(("train", name, pairs, mode))
        if mode == fail_mode:
            raise RuntimeError("no C++ compiler found\n(the rest of a long message)")
        return {"samples_per_s": 100.0, "step_ms": 20.0}

    def latency(name, device, repeats, workdir):
        calls.append(("latency", name))
        return {"eager_ms": 1.0, "onnxruntime_ms": 2.0, "onnxruntime_provider": "CPUExecutionProvider",
                "torch_export_ms": 1.5}

    def online_generation(device, pairs):
        calls.append(("online",))
        if stop_at_online:
            raise KeyboardInterrupt  # what a lease's time limit does to the run, from outside
        return 5.0

    monkeypatch.setattr(gpu_check, "training_rate", training_rate)
    monkeypatch.setattr(gpu_check, "latency", latency)
    monkeypatch.setattr(gpu_check, "online_generation", online_generation)


def test_gpu_check_measures_the_quick_figures_of_every_row_before_any_compiled_step(tmp_path):
    figures = gpu_check.plan(["table1_row6", "table2_row6"], (16, 64, 256), "cuda", 5, "inductor", tmp_path)
    keys = [figure.keys for figure in figures]  # the plan is made without measuring anything
    kinds = [k[3].split("_b")[0] if k[-2:-1] == ("train",) else k[-1] for k in keys]
    last_quick = max(i for i, kind in enumerate(kinds) if kind != "compiled")
    assert kinds.index("compiled") > last_quick  # every eager step, latency and the generation come first
    assert kinds.index("latency") > max(i for i, kind in enumerate(kinds) if kind in ("fp32", "bf16"))
    compiled = [k[3] for k in keys if k[-1].startswith("compiled")]
    assert compiled == ["compiled_b256"] * 2 + ["compiled_b64"] * 2 + ["compiled_b16"] * 2  # the recipe's first
    assert len(keys) == len(set(keys)) == 2 * 3 * 3 + 2 + 1  # each figure once


def test_a_failing_gpu_check_figure_is_recorded_and_the_others_are_still_measured(tmp_path, monkeypatch, capsys):
    calls: list = []
    _recorded_figures(monkeypatch, calls, fail_mode="compiled")
    out = tmp_path / "g.json"
    results = gpu_check.main(["--rows", "table1_row6,table2_row6", "--budget-s", "1e9", "--out", str(out)])
    for name in ("table1_row6", "table2_row6"):
        train = results["rows"][name]["train"]
        assert train["compiled_b2"] == "failed: RuntimeError: no C++ compiler found"
        assert train["fp32_b2"]["samples_per_s"] == 100.0 and train["bf16_b2"]["samples_per_s"] == 100.0
        assert results["rows"][name]["latency"]["eager_ms"] == 1.0
    assert results["complete"] is True and json.loads(out.read_text()) == json.loads(json.dumps(results))
    assert "failed: RuntimeError" in gpu_check.report(results)
    assert "Traceback" in capsys.readouterr().err  # the whole error, for whoever reads the log
    assert calls[-2:] == [("train", "table1_row6", 2, "compiled"), ("train", "table2_row6", 2, "compiled")]


def test_a_gpu_check_stopped_from_outside_leaves_what_it_measured(tmp_path, monkeypatch):
    calls: list = []
    _recorded_figures(monkeypatch, calls, stop_at_online=True)
    out = tmp_path / "g.json"
    with pytest.raises(KeyboardInterrupt):
        gpu_check.main(["--rows", "table2_row6", "--budget-s", "1e9", "--out", str(out)])
    left = json.loads(out.read_text())
    assert left["complete"] is False
    row = left["rows"]["table2_row6"]
    assert row["train"]["fp32_b2"]["samples_per_s"] == 100.0 and row["latency"]["onnxruntime_ms"] == 2.0
    assert row["train"]["compiled_b2"] == "not reached" and left["online_generation_pairs_per_s"] == "not reached"
    assert not list(tmp_path.glob("*.partial"))  # written whole each time, never left half-written

PUBLISHED = os.environ.get("POSENET_PLANAR_DIR")


@pytest.mark.skipif(not PUBLISHED or not Path(PUBLISHED, "models").is_dir(),
                    reason="set POSENET_PLANAR_DIR to a checkout of github.com/tudelft/PoseNet_Planar")
def test_the_published_implementation_builds_and_steps_each_row():
    from hydra.utils import instantiate

    from benchmarks import published
    from benchmarks.models import training_batch
    from posenet_lab.configs import compose
    from posenet_lab.training import PoseNetModule

    modules = published.load(PUBLISHED)
    for row in published.ROWS:
        model = instantiate(compose("train", [f"model={row}"]).model)
        net = published.build(modules, row, "none", tuple(model.image_hw))
        img1, img2, homo8 = training_batch(model, pairs=2)
        data = PoseNetModule.training_batch({"img1": img1, "img2": img2, "homo8": homo8}, bidirectional=True)
        before = [p.detach().clone() for p in net.parameters()]
        published.make_step(modules, net, (data.img1[:2], data.img2[:2], data.pose_input[:2], data.pose_input[2:]))()
        assert any(not torch.equal(a, b) for a, b in zip(before, net.parameters()))  # Adam moved the weights


def test_interleaved_timing_runs_the_functions_in_turn_in_blocks():
    from benchmarks.timing import interleaved_median_ms

    calls = []
    fns = {name: (lambda name=name: calls.append(name)) for name in ("ours", "theirs")}
    medians = interleaved_median_ms(fns, repeats=2, warmup=1, block=3)
    assert set(medians) == {"ours", "theirs"} and all(ms >= 0 for ms in medians.values())
    timed = calls[2:]  # after one warm-up call each
    assert timed == ["ours"] * 3 + ["theirs"] * 3 + ["ours"] * 3 + ["theirs"] * 3


def test_models_benchmark_times_the_published_steps_in_turn_with_ours_then_its_inference(monkeypatch):
    """``bench_row`` with a stand-in for the published implementation: its training step is timed in the same
    repeats as ours, and its inference is made (which puts the published network in eval mode) only afterwards."""
    from benchmarks import models

    events = []

    def fake_forms(published, name, model, batch):
        assert published == "checkout" and name == "table2_row6" and batch[0].shape == (16, 1, 224, 320)

        def make_infer():
            events.append("make_infer")
            return lambda: events.append("infer")

        return {"train_step": lambda: events.append("step"), "make_infer": make_infer}

    monkeypatch.setattr(models, "published_forms", fake_forms)
    # inductor=False: compile_for_inference, 20-45 s of compilation, has its own test
    # (tests/models/test_model_export.py)
    row = models.bench_row("table2_row6", repeats=1, devices=["cpu"], published="checkout", inductor=False)
    assert events.index("make_infer") == events.count("step") == 2 + 1  # two warm-up steps and one timed
    assert events.count("infer") == 5 + 20  # warm-up, then one block of 20
    assert row["published_train_step_ms"] >= 0 and row["published_infer_ms"] >= 0
    assert {"train_step_ms", "train_step_bf16_ms", "train_step_channels_last_ms", "train_step_bf16_channels_last_ms",
            "infer_onnxruntime_ms", "infer_torchscript_ms"} <= set(row)


def test_models_benchmark_compiles_the_step_as_training_does():
    """``--compile``: the float32 and bf16 steps go through training's ``compile`` setting (the network and the
    loss captured as graphs, here by a recording backend), and the first call of each, the compilation, is timed."""
    from hydra.utils import instantiate

    from benchmarks import models
    from posenet_lab.configs import compose

    from .helpers import RECORDED_GRAPHS, recording_backend

    model = instantiate(compose("train", ["model=table1_row8"]).model).train()
    RECORDED_GRAPHS.clear()
    steps, seconds = models.compiled_steps(model, models.training_batch(model, pairs=2), "cpu", recording_backend())
    assert set(steps) == {"train_step_compiled", "train_step_bf16_compiled"}
    assert set(seconds) == {"compile_s", "compile_bf16_s"} and all(s > 0 for s in seconds.values())
    captured = len(RECORDED_GRAPHS)
    assert captured >= 2 and all("grid_sample" in code for code in RECORDED_GRAPHS)  # float32, then bf16
    for step in steps.values():
        step()
    assert len(RECORDED_GRAPHS) == captured  # compiled once: later steps reuse the graphs
