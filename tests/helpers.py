"""Helpers shared by the training tests: composed configs in tmp_path (the lightning-hydra-template's way), and a
``torch.compile`` backend that records what it is given, and whether inductor finds a C++ compiler."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from hydra.core.hydra_config import HydraConfig
from omegaconf import open_dict

from posenet_lab.configs import compose

# inductor compiles C++ on a CPU, with $CXX or g++ (torch._inductor.config.cpp.cxx): is there none here?
NO_CXX = not any(shutil.which(c) for c in (os.environ.get("CXX", "g++"), "g++", "c++", "clang++"))
SIZES = {"train": 24, "val": 8, "test": 8}  # the tiny_data fixture's split sizes (conftest.py)


def make_cfg(tmp_path: Path, data_root: Path, *overrides: str):
    base = [
        f"data.root={data_root}",
        f"+data.num_pairs={{train: {SIZES['train']}, val: {SIZES['val']}, test: {SIZES['test']}}}",
        "data.batch_size=2",
        "data.num_workers=0",
        f"paths.log_dir={tmp_path / 'logs'}",
        "callbacks=no_progress",
        "logger=csv",
        "trainer.enable_progress_bar=false",
        "trainer.accelerator=cpu",
    ]
    keys = {o.split("=", 1)[0].lstrip("+~") for o in overrides}
    base = [b for b in base if b.split("=", 1)[0].lstrip("+") not in keys]  # an override replaces the default
    cfg = compose("train", base + list(overrides), return_hydra_config=True)
    with open_dict(cfg):
        cfg.paths.output_dir = str(tmp_path / "run")
        cfg.hydra.runtime.output_dir = str(tmp_path / "run")
        cfg.hydra.job.num = 0
    HydraConfig().set_config(cfg)
    return cfg


def short(*overrides: str) -> list[str]:
    return ["trainer.max_epochs=1", "trainer.limit_train_batches=2", "trainer.limit_val_batches=1",
            "trainer.limit_test_batches=1", *overrides]


RECORDING_BACKEND = "posenet_test_recording"
RECORDED_GRAPHS: list[str] = []  # the code of every graph the recording backend was given, in order


def recording_backend() -> str:
    """The name of a ``torch.compile`` backend (registered on first use) that appends each captured graph's code to
    :data:`RECORDED_GRAPHS` and runs the graph as captured (the same operations as eager mode)."""
    import torch._dynamo

    if RECORDING_BACKEND not in torch._dynamo.list_backends(exclude_tags=()):
        def record(graph_module, example_inputs):
            RECORDED_GRAPHS.append(graph_module.code)
            return graph_module.forward

        torch._dynamo.register_backend(record, name=RECORDING_BACKEND)
    return RECORDING_BACKEND
