"""Generating a configured preset on first use (the embedded default data: no downloads)."""

from __future__ import annotations

import logging
from pathlib import Path

from data_gen.config import identity, validate
from data_gen.generate import generate
from data_gen.store import DatasetError, open_native
from posenet_lab.configs import compose

log = logging.getLogger(__name__)


def ensure_generated(preset: str, out: str | Path, split: str, seed: int = 0, workers: int | None = None,
                     num_pairs: int | None = None) -> Path:
    """Generate ``data_gen=<preset>`` for ``split`` into ``out`` unless a complete copy is already there.

    The generator itself keeps the cache honest: a folder made with another config is refused (with a message
    naming it), a partial one is finished.
    """
    out = Path(out)
    try:
        group = open_native(out)
        done = bool(group["done"][:].all())
    except (DatasetError, FileNotFoundError, KeyError):
        done = False
    overrides = [f"data_gen={preset}", f"split={split}", f"out={out}", f"seed={seed}", "progress=true"]
    if workers is not None:
        overrides.append(f"workers={workers}")
    if num_pairs is not None:
        overrides.append(f"num_pairs={num_pairs}")
    cfg = compose("generate", overrides)
    if done:
        _, config_hash = identity(cfg, validate(cfg))
        if group.attrs.get("config_hash") == config_hash:
            return out
    log.info("generating data_gen=%s split=%s into %s (cached for later runs)", preset, split, out)
    generate(cfg)
    return out
