"""experiment=gpu_paper/<row>: the paper's rows at the paper's sample count in fewer, larger steps (issue 14).

No GPU runs in CI: the composition is checked against the paper rows, and the recipe trains on the CPU through
the same code (device cache, bf16 autocast, the scaled learning rate)."""

from __future__ import annotations

import math

import pytest

from posenet_lab.configs import compose
from posenet_lab.train import train
from posenet_lab.precision import native_bf16

from .helpers import make_cfg, short

ROWS = ["table1_row6", "table2_row4", "table2_row6", "table3_row4_selfsup"]


@pytest.mark.parametrize("row", ROWS)
def test_gpu_paper_is_its_paper_row_at_the_paper_sample_count(row):
    gpu = compose("train", [f"experiment=gpu_paper/{row}"])
    paper = compose("train", [f"experiment=paper/{row}"])
    for group in ("model", "loss"):
        assert gpu[group] == paper[group], group
    assert gpu.data.target == paper.data.target and gpu.data.generate == paper.data.generate == "paper"
    assert gpu.trainer.max_epochs == paper.trainer.max_epochs == 25  # epochs of the same pairs: the same samples
    assert list(gpu.scheduler.milestones) == list(paper.scheduler.milestones)  # halvings after the same samples
    assert gpu.data.batch_size == 16 * paper.data.batch_size and paper.data.batch_size == 16
    assert gpu.optimizer.lr == paper.optimizer.lr and gpu.optimizer.lr_scaling == "sqrt"
    assert gpu.optimizer.reference_batch_size == paper.data.batch_size
    assert gpu.data.cache == "device"
    assert gpu.trainer.precision == ("bf16-mixed" if native_bf16("gpu") else "32-true")
    assert row in gpu.tags


def test_gpu_paper_trains_on_the_cpu_through_the_same_code(tmp_path, tiny_data):
    cfg = make_cfg(tmp_path, tiny_data, "experiment=gpu_paper/table2_row6", "data.generate=quick",
                   "trainer.accelerator=cpu", "trainer.precision=bf16-mixed", "data.batch_size=4",
                   "optimizer.warmup_pairs=0", *short())
    result = train(cfg)
    assert result["global_step"] == 2 and math.isfinite(result["metrics"]["train/loss"])
    # batch 4 against the reference 16: the square-root rule halves the paper's 2e-4
    assert result["metrics"]["lr-Adam"] == pytest.approx(2e-4 * math.sqrt(4 / 16))
