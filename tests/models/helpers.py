"""Shared by the model tests: every model config's name, and building a network from its config."""

from __future__ import annotations

from hydra.utils import instantiate

from posenet_lab.configs import compose
from posenet_lab.summary import model_names

MODELS = model_names()


def build(name: str, *overrides: str):
    return instantiate(compose("train", [f"model={name}", *overrides]).model)


def block_kinds(name: str) -> set[str]:
    """The block kinds a model config uses."""
    model = compose("train", [f"model={name}"]).model
    blocks = model.blocks if "blocks" in model else [model.block]
    return {block.get("kind", "conv") for block in blocks}
