"""Generating a configured preset on first use (the embedded default data: no downloads)."""

from __future__ import annotations

import logging
from pathlib import Path

from omegaconf import DictConfig

from data_gen.config import identity, validate
from data_gen.pipeline import generate
from .store import DatasetError, open_native
from posenet_lab.configs import compose

log = logging.getLogger(__name__)


def generate_config(preset: str, out: str | Path, split: str, seed: int = 0, workers: int | None = None,
                    num_pairs: int | None = None,
                    overrides: list[str] | tuple[str, ...] = ()) -> tuple[DictConfig, int]:
    """The ``generate`` config of one split, checked (a bad preset or override raises, naming it), and its pairs."""
    settings = [f"data_gen={preset}", f"split={split}", f"out={out}", f"seed={seed}", "progress=true"]
    if workers is not None:
        settings.append(f"workers={workers}")
    if num_pairs is not None:
        settings.append(f"num_pairs={num_pairs}")
    try:
        cfg = compose("generate", settings + list(overrides))
        pairs = validate(cfg)
    except Exception as err:
        if not overrides:
            raise
        raise ValueError(f"data.generate_overrides.{split}={list(overrides)}: {err}") from err
    return cfg, pairs


def pending_generation(preset: str, out: str | Path, split: str, seed: int = 0, workers: int | None = None,
                       num_pairs: int | None = None,
                       overrides: list[str] | tuple[str, ...] = ()) -> DictConfig | None:
    """The checked ``generate`` config of ``split`` if ``out`` still needs generating; ``None`` if a complete copy
    is already there.

    ``overrides`` are more ``generate`` settings (e.g. ``["data_gen.blur.adaptive=true"]``); they are part of the
    data set's config hash like every other setting. Raises for a bad setting (naming it) and for a folder made
    with another config (a partial one with this config is returned, to be finished).
    """
    out = Path(out)
    existing_hash = None
    try:
        group = open_native(out)
        existing_hash = group.attrs.get("config_hash")
        done = bool(group["done"][:].all())
    except (DatasetError, FileNotFoundError, KeyError):
        done = False
    cfg, pairs = generate_config(preset, out, split, seed, workers, num_pairs, overrides)
    _, config_hash = identity(cfg, pairs)
    if existing_hash is not None and existing_hash != config_hash:
        # The generator's own advice (overwrite=true) is not a train setting: say what works here.
        raise DatasetError(
            f"{str(out)!r} holds a {split} set generated with other settings than this run asks for (data_gen="
            f"{preset}, seed={seed}, num_pairs={num_pairs if num_pairs is not None else 'the preset split size'}"
            + "".join(f", {o}" for o in overrides) + "); "
            f"point data.root at another folder, or delete {str(out)!r} to have it generated anew"
        )
    return None if done else cfg


def generate_pending(cfg: DictConfig) -> None:
    """Generate a split :func:`pending_generation` returned."""
    log.info("generating data_gen=%s split=%s into %s (cached for later runs)", cfg.data_gen.get("name"), cfg.split,
             cfg.out)
    generate(cfg)


def ensure_generated(preset: str, out: str | Path, split: str, seed: int = 0, workers: int | None = None,
                     num_pairs: int | None = None, overrides: list[str] | tuple[str, ...] = ()) -> Path:
    """Generate ``data_gen=<preset>`` for ``split`` into ``out`` unless a complete copy is already there.

    The generator keeps the cache honest: a folder made with another config is refused (with a message naming
    it), a partial one is finished (:func:`pending_generation`).
    """
    cfg = pending_generation(preset, out, split, seed, workers, num_pairs, overrides)
    if cfg is not None:
        generate_pending(cfg)
    return Path(out)
