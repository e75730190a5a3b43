from __future__ import annotations

import os
from pathlib import Path

import pytest

from posenet_lab.configs import compose as compose_config
from posenet_lab.data import ensure_generated

from .helpers import SIZES

REPO = Path(__file__).resolve().parents[1]
FIXTURES = Path(os.environ.get("POSENET_FIXTURES", REPO.parent / "shared" / "fixtures" / "posenet_planar"))


def pytest_configure(config):
    """Under pytest-xdist (``make test`` runs ``-n auto``), each worker's torch computes on its share of the cores
    instead of every worker on all of them."""
    workers = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    if workers > 1:
        import torch

        torch.set_num_threads(max(1, (os.cpu_count() or 1) // workers))


@pytest.fixture
def planar_fixture_root() -> Path:
    """The paper's three published example pairs; skipped when the shared fixtures are absent."""
    if not (FIXTURES / "train").is_dir():
        pytest.skip(f"PoseNet_Planar fixtures not found at {FIXTURES}")
    return FIXTURES


@pytest.fixture
def generate_cfg(tmp_path):
    """A factory for small ``generate`` configs writing into ``tmp_path``."""

    def make(*overrides: str, out: str | Path | None = None):
        base = [f"out={out or tmp_path / 'data'}", "progress=false", "workers=1", "chunk_size=4", "num_pairs=8"]
        return compose_config("generate", base + list(overrides))

    return make


@pytest.fixture(scope="session")
def tiny_data(tmp_path_factory) -> Path:
    """A small native data set of the quick preset (24 / 8 / 8 pairs), generated once per session."""
    root = tmp_path_factory.mktemp("data")
    for split, size in SIZES.items():
        ensure_generated("quick", root / split, split, seed=0, workers=1, num_pairs=size)
    return root
