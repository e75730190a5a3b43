from __future__ import annotations

import os
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

REPO = Path(__file__).resolve().parents[1]
CONF = REPO / "conf"
FIXTURES = Path(os.environ.get("POSENET_FIXTURES", REPO.parent / "shared" / "fixtures" / "posenet_planar"))


@pytest.fixture
def planar_fixture_root() -> Path:
    """The paper's three published example pairs; skipped when the shared fixtures are absent."""
    if not (FIXTURES / "train").is_dir():
        pytest.skip(f"PoseNet_Planar fixtures not found at {FIXTURES}")
    return FIXTURES


def compose_config(name: str, overrides: list[str]):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose(config_name=name, overrides=overrides)


@pytest.fixture
def generate_cfg(tmp_path):
    """A factory for small ``generate`` configs writing into ``tmp_path``."""

    def make(*overrides: str, out: str | Path | None = None):
        base = [f"out={out or tmp_path / 'data'}", "progress=false", "workers=1", "chunk_size=4", "num_pairs=8"]
        return compose_config("generate", base + list(overrides))

    return make
