"""Evaluation: the inlier rate's MATLAB semantics, feature baselines, the evaluate and report apps."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from data_gen.generate import generate
from posenet_lab.baselines import available
from posenet_lab.configs import compose
from posenet_lab.evaluate import EvaluationError, evaluate
from posenet_lab.metrics.inliers import MAD_SCALE, inlier_mask, isoutlier_movmedian
from posenet_lab.report import main as report_main
from posenet_lab.runs import RunError

from ..helpers import NO_CXX


def reference_isoutlier(x: np.ndarray, k: int) -> np.ndarray:
    """MATLAB isoutlier(x, 'movmedian', k), written out element by element."""
    n = len(x)
    before = k // 2 if k % 2 == 0 else (k - 1) // 2
    after = k - 1 - before
    out = np.zeros(n, dtype=bool)
    for i in range(n):
        w = x[max(0, i - before): min(n, i + after + 1)]
        m = np.median(w)
        out[i] = abs(x[i] - m) > 3 * MAD_SCALE * np.median(np.abs(w - m))
    return out


@pytest.mark.parametrize("window", [1, 2, 3, 10, 11, 50, 51, 999])
def test_isoutlier_matches_a_direct_reference(window):
    rng = np.random.default_rng(window)
    x = np.cumsum(rng.normal(size=600)) * 0.1 + rng.normal(size=600)
    planted = rng.choice(600, 30, replace=False)
    x[planted] += rng.choice([-1, 1], 30) * rng.uniform(8, 20, 30)
    x[0] += 25  # at the start, where the window is truncated
    x[-1] -= 25  # and at the end
    got = isoutlier_movmedian(x, window)
    assert np.array_equal(got, reference_isoutlier(x, window))
    if window >= 10:
        assert got[planted].mean() > 0.8 and got[0] and got[-1]


def test_inlier_mask_rejects_a_prediction_when_any_axis_is_an_outlier():
    rng = np.random.default_rng(0)
    truth = rng.uniform(-1, 1, size=(400, 3))
    errors = rng.normal(scale=0.01, size=(400, 3))
    errors[7, 2] = 1.0
    errors[100, 0] = -1.0
    mask = inlier_mask(errors, truth, window=100)
    assert not mask[7] and not mask[100]
    assert mask.mean() > 0.95


def make_set(root: Path, *overrides: str, pairs: int = 12) -> Path:
    cfg = compose("generate", [f"out={root}", "progress=false", "workers=1", "chunk_size=4", f"num_pairs={pairs}",
                               "split=test", *overrides])
    generate(cfg)
    return root


@pytest.fixture(scope="module")
def sharp_and_blurry(tmp_path_factory):
    base = tmp_path_factory.mktemp("sweeps")
    sharp = make_set(base / "sharp", "data_gen=blur_sweep", "data_gen.timing.exposure_s=[0.0002,0.0002]", pairs=24)
    blurry = make_set(base / "blurry", "data_gen=blur_sweep", "data_gen.timing.exposure_s=[0.02,0.02]", pairs=24)
    return sharp, blurry


def eval_cfg(*overrides: str):
    return compose("evaluate", list(overrides))


def test_baselines_recover_sharp_pairs_and_degrade_with_blur(sharp_and_blurry, tmp_path):
    sharp, blurry = sharp_and_blurry
    names = [n for n in available() if n != "fast"]
    results = {}
    for label, root in (("sharp", sharp), ("blurry", blurry)):
        results[label] = evaluate(eval_cfg(f"data.root={root}", f"baselines=[{','.join(names)}]",
                                           f"out={tmp_path / label}", "window=500", "plots=false"))
    zero = np.array(results["sharp"]["zero"]["epe_median_abs"])
    for name in names:
        sharp_median = np.array(results["sharp"][name]["epe_median_abs"])
        assert (sharp_median < (0.05 if name == "sift" else 0.3) * zero).all(), (name, sharp_median, zero)
    # Blur shows in the failures (fewer than 2 inliers: a zero prediction, counted) more than in the medians.
    total_failures = {label: sum(results[label][n]["failure_rate"] for n in names) for label in results}
    assert total_failures["blurry"] > total_failures["sharp"]


def test_sweep_plots_are_written(sharp_and_blurry, tmp_path):
    _, blurry = sharp_and_blurry
    result = evaluate(eval_cfg(f"data.root={blurry}", "baselines=[orb]", f"out={tmp_path}", "plots=auto"))
    names = {Path(p).name for p in result["plots"]}
    assert "error_vs_exposure.png" in names and "errors_orb.png" in names


def test_unknown_and_non_free_baselines_are_refused(sharp_and_blurry, tmp_path):
    sharp, _ = sharp_and_blurry
    with pytest.raises(EvaluationError, match="baselines='harris' is unknown; expected one of \\['network', 'zero', "
                                              "'oracle', 'sift', 'orb'"):
        evaluate(eval_cfg(f"data.root={sharp}", "baselines=[harris]", f"out={tmp_path}"))
    with pytest.raises(EvaluationError, match="SURF is non-free"):
        evaluate(eval_cfg(f"data.root={sharp}", "baselines=[surf]", f"out={tmp_path}"))


@pytest.mark.parametrize("override,message", [
    ("data.limit=0", "data.limit=0 must be a whole number >= 1 \\(or null for every pair\\)"),
    ("data.limit=-3", "data.limit=-3 must be a whole number >= 1"),
    ("window=0", "window=0 must be a whole number >= 1"),
    ("window=-5", "window=-5 must be a whole number >= 1"),
])
def test_bad_counts_fail_before_any_work(sharp_and_blurry, tmp_path, override, message):
    sharp, _ = sharp_and_blurry
    with pytest.raises(EvaluationError, match=message):
        evaluate(eval_cfg(f"data.root={sharp}", "baselines=[orb]", f"out={tmp_path / 'out'}", override))
    assert not (tmp_path / "out").exists()


def test_an_unwritable_out_is_named_before_any_work(sharp_and_blurry, tmp_path):
    sharp, _ = sharp_and_blurry
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    with pytest.raises(EvaluationError, match="cannot write the evaluation into .*a_file/eval"):
        evaluate(eval_cfg(f"data.root={sharp}", "baselines=[orb]", f"out={blocker / 'eval'}"))


def test_a_second_evaluation_into_the_same_folder_at_once_is_refused(sharp_and_blurry, tmp_path):
    import os

    from posenet_lab.data.store import DatasetError

    sharp, _ = sharp_and_blurry
    (tmp_path / ".eval.lock").write_text(str(os.getppid()))  # a live process is writing tmp_path/eval
    with pytest.raises(DatasetError, match=r"out='.*eval' is being written by process \d+"):
        evaluate(eval_cfg(f"data.root={sharp}", "baselines=[orb]", f"out={tmp_path / 'eval'}"))
    assert not (tmp_path / "eval" / "metrics.json").exists()
    (tmp_path / ".eval.lock").unlink()
    evaluate(eval_cfg(f"data.root={sharp}", "baselines=[orb]", f"out={tmp_path / 'eval'}"))  # then it runs
    assert (tmp_path / "eval" / "metrics.json").exists() and not (tmp_path / ".eval.lock").exists()


def test_one_baseline_name_without_brackets_is_a_list_of_one(sharp_and_blurry, tmp_path):
    sharp, _ = sharp_and_blurry
    result = evaluate(eval_cfg(f"data.root={sharp}", "baselines=orb", f"out={tmp_path}", "data.limit=4", "plots=false"))
    assert result["pairs"] == 4 and "failure_rate" in result["orb"]


@pytest.fixture(scope="module")
def trained_run(tmp_path_factory, sharp_and_blurry):
    """A one-epoch run of table1_row8 on the sharp set (its config saved as the train app does)."""
    from hydra.core.hydra_config import HydraConfig
    from omegaconf import open_dict

    from posenet_lab.train import train

    sharp, _ = sharp_and_blurry
    run = tmp_path_factory.mktemp("run")
    data = sharp.parent / "data"
    for split in ("train", "val", "test"):
        if not (data / split).exists():
            (data).mkdir(exist_ok=True)
            (data / split).symlink_to(sharp, target_is_directory=True)
    cfg = compose("train", [f"data.root={data}", "data=native", "model=table1_row8", "loss=supervised",
                            "data.batch_size=2", "data.num_workers=0", "callbacks=no_progress",
                            "trainer.enable_progress_bar=false", "trainer.max_epochs=1",
                            "trainer.limit_train_batches=2", "trainer.limit_val_batches=1", "test=false",
                            "export=false"], return_hydra_config=True)
    with open_dict(cfg):
        cfg.paths.output_dir = str(run)
        cfg.hydra.runtime.output_dir = str(run)
        cfg.hydra.job.num = 0
    HydraConfig().set_config(cfg)
    train(cfg)
    assert (run / "config.yaml").exists()  # train() records the run's config itself
    return run


@pytest.mark.parametrize("backend", ["torch", "onnx", pytest.param("inductor", marks=pytest.mark.skipif(
    NO_CXX, reason="inductor on a CPU needs a C++ compiler"))])
def test_evaluate_a_run_against_baselines(trained_run, sharp_and_blurry, backend):
    sharp, _ = sharp_and_blurry
    result = evaluate(eval_cfg(f"run={trained_run}", f"data.root={sharp}", f"backend={backend}", "baselines=[orb]",
                               "data.name=sharp", "attitude_noise_deg=0.5", "plots=false", "batch_size=8"))
    out = trained_run / "eval" / "sharp"
    saved = json.loads((out / "metrics.json").read_text())
    assert {"network", "zero", "orb"} <= set(saved)
    for method in ("network", "zero", "orb"):
        entry = saved[method]
        assert len(entry["epe_std"]) == len(entry["epe_median_abs"]) == len(entry["rmse"]) == 3
        assert 0 <= entry["inlier_rate"] <= 1 and 0 <= entry["failure_rate"] <= 1
    assert "pairs_per_s" in saved["network"] and result["backend"] == backend  # timed, whatever the speed
    # Where the squared error comes from, by the generator's texture names.
    budget = saved["network"]["error_budget"]
    assert budget["worst_pairs"] == 1 and 0 < budget["worst_share"] <= 1
    assert sum(v["pairs"] for v in budget["by_source"].values()) == 24
    assert sum(v["share"] for v in budget["by_source"].values()) == pytest.approx(1.0)
    assert all(w["source"].startswith(("procedural:", "skimage:")) for w in budget["worst"])
    # Beside the training curves: one HParams row, the network's numbers and a table of every method.
    assert list((trained_run / "tensorboard" / "eval_sharp").glob("events.out.tfevents.*"))
    predictions = np.load(out / "predictions.npz")
    assert predictions["t_network"].shape == (24, 3) and predictions["t_orb"].shape == (24, 3)


def test_with_out_given_nothing_is_written_into_the_run(trained_run, sharp_and_blurry, tmp_path):
    sharp, _ = sharp_and_blurry
    before = sorted(p.relative_to(trained_run) for p in trained_run.rglob("*"))
    evaluate(eval_cfg(f"run={trained_run}", f"data.root={sharp}", f"out={tmp_path / 'elsewhere'}", "plots=false",
                      "data.limit=8"))
    assert sorted(p.relative_to(trained_run) for p in trained_run.rglob("*")) == before
    assert (tmp_path / "elsewhere" / "metrics.json").exists()
    assert list((tmp_path / "elsewhere" / "tensorboard").rglob("events.out.tfevents.*"))


def test_evaluation_errors_name_the_problem(trained_run, sharp_and_blurry, tmp_path):
    sharp, _ = sharp_and_blurry
    empty = tmp_path / "empty_run"
    empty.mkdir()
    (empty / "config.yaml").write_text((trained_run / "config.yaml").read_text())
    with pytest.raises(RunError, match="no checkpoints"):
        evaluate(eval_cfg(f"run={empty}", f"data.root={sharp}"))
    small = make_set(tmp_path / "small", "data_gen=quick", "data_gen.image={width: 160, height: 112}",
                     "data_gen.intrinsics={fx: 79.5, fy: 79.5, cx: 79.5, cy: 55.5}", pairs=4)
    with pytest.raises(EvaluationError, match="images of 112x160 but the run's model 'table1_row8' takes 224x320"):
        evaluate(eval_cfg(f"run={trained_run}", f"data.root={small}"))


def test_report_collects_runs(trained_run, sharp_and_blurry, tmp_path):
    sharp, _ = sharp_and_blurry
    evaluate(eval_cfg(f"run={trained_run}", f"data.root={sharp}", "baselines=[orb]", "data.name=sharp_report",
                      "plots=true"))
    assert report_main([f"runs={trained_run}", f"out={tmp_path}"]) == 0
    markdown = (tmp_path / "report.md").read_text()
    assert "| table1_row8 | 4 |" in markdown and "1.276M" in markdown and "| orb |" in markdown
    saved = json.loads((trained_run / "eval" / "sharp_report" / "metrics.json").read_text())
    share = f"{100 * saved['network']['error_budget']['worst_share']:.0f}"
    assert "worst 1 % of pairs' share" in markdown
    table3 = next(line for line in markdown.splitlines() if line.startswith("| 0 | table1_row8 | supervised ("))
    assert "| supervised (supervised) | mid |" in table3 and " | 1 | 2 | " in table3  # 1 epoch of 2 steps
    assert any(line.startswith("| 0 | sharp_report | network |") and f"| {share} |" in line
               for line in markdown.splitlines())
    page = (tmp_path / "report.html").read_text()
    assert "<table>" in page and "data:image/png;base64," in page
    with pytest.raises(SystemExit, match="neither a training run nor a sweep"):
        report_main([f"runs={tmp_path}", f"out={tmp_path / 'r2'}"])
