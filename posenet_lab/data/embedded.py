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
    existing_hash = None
    try:
        group = open_native(out)
        existing_hash = group.attrs.get("config_hash")
        done = bool(group["done"][:].all())
    except (DatasetError, FileNotFoundError, KeyError):
        done = False
    overrides = [f"data_gen={preset}", f"split={split}", f"out={out}", f"seed={seed}", "progress=true"]
    if workers is not None:
        overrides.append(f"workers={workers}")
    if num_pairs is not None:
        overrides.append(f"num_pairs={num_pairs}")
    cfg = compose("generate", overrides)
    _, config_hash = identity(cfg, validate(cfg))
    if existing_hash is not None and existing_hash != config_hash:
        # The generator's own advice (overwrite=true) is not a train setting: say what works here.
        raise DatasetError(
            f"{str(out)!r} holds a {split} set generated with other settings than this run asks for (data_gen="
            f"{preset}, seed={seed}, num_pairs={num_pairs if num_pairs is not None else 'the preset split size'}); "
            f"point data.root at another folder, or delete {str(out)!r} to have it generated anew"
        )
    if done:
        return out
    log.info("generating data_gen=%s split=%s into %s (cached for later runs)", preset, split, out)
    generate(cfg)
    return out
